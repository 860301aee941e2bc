import harness


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not harness.ERRORS:
        return
    tr = terminalreporter
    tr.section("ambf-force vs Pinocchio: max error over all states (tolerance %.0e)" % harness.RTOL)
    tr.write_line("elementwise = max |a-b| / max(1,|b|);  normwise = max over states of "
                  "max|a-b| / max|b|")
    tr.write_line(f"{'model':<22} {'quantity':<32} {'elementwise':>12} {'normwise':>12} {'worst state':>12}")
    for (model, qty), (e1, e2, w) in sorted(harness.ERRORS.items()):
        flag = "" if (e1 <= harness.RTOL and e2 <= harness.RTOL) else "  <-- FAIL"
        tr.write_line(f"{model:<22} {qty:<32} {e1:12.3e} {e2:12.3e} {w:12d}{flag}")
