"""Suite-wide: the closing line counts the tests skipped for a missing optional input (../shared/data)."""
from data_paths import MISSING_DATA, SHARED_DATA


def pytest_terminal_summary(terminalreporter):
    skipped = terminalreporter.stats.get('skipped', [])
    missing = [r for r in skipped if MISSING_DATA in str(getattr(r, 'longrepr', ''))]
    other = len(skipped) - len(missing)
    terminalreporter.write_line(
        f'skipped for missing data: {len(missing)} (optional inputs in {SHARED_DATA})'
        + (f'; skipped for other reasons: {other}' if other else ''))
