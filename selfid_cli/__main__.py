from selfid_cli.cli.main import main

main()
