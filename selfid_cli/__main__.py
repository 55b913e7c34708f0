from selfid_cli.cli import main

main()
