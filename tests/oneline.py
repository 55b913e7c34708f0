"""What every refusal of a bad input looks like: one line ``selfid: error: ...`` naming it, the
exit code, no traceback."""


def one_line(code, out, err, needle, exit_code=2):
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == exit_code, out + err
    assert len(lines) == 1 and lines[0].startswith("selfid: error: ") and needle in lines[0], err
    assert "Traceback" not in out + err
