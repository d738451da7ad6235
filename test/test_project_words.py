"""Project files speak of the project: none of the words below appears in a tracked file.

The words tell how the work was done, not what the project does. Technical uses stay allowed: pytest's
scope='session' fixtures and a word inside a URL.
"""
import os
import re
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORDS = re.compile(r'\b(sessions?|reviewers?|throwaway|tried and dropped)\b', re.IGNORECASE)
ALLOWED = (re.compile(r'''scope\s*=\s*['"]session['"]'''), re.compile(r'\w+://\S+'))


def tracked_files():
    out = subprocess.run(['git', '-C', ROOT, 'ls-files', '-z'], capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip(f'not a git checkout: {out.stderr.strip()}')
    return [f for f in out.stdout.split('\0') if f]


def offending_lines(text):
    """(line number, word) of every listed word outside the allowed technical uses."""
    hits = []
    for n, line in enumerate(text.splitlines(), 1):
        for pattern in ALLOWED:
            line = pattern.sub(' ', line)
        hits += [(n, m.group(0)) for m in WORDS.finditer(line)]
    return hits


def test_the_check_finds_the_words_and_spares_technical_uses():
    assert [w for _, w in offending_lines('A Session of work.\nreviewers said; a throwaway script')] == \
        ['Session', 'reviewers', 'throwaway']
    assert offending_lines("@pytest.fixture(scope='session')\nsee http://x.org/session/1\nstart_new_session=True") == []
    assert offending_lines('sessionless, obsessions') == []


def test_no_tracked_file_uses_the_words():
    this = os.path.relpath(os.path.abspath(__file__), ROOT)
    found = []
    for path in tracked_files():
        full = os.path.join(ROOT, path)
        if path == this or not os.path.isfile(full):
            continue
        with open(full, 'rb') as f:
            data = f.read()
        if b'\0' in data[:4096]:
            continue  # binary (images, bags)
        found += [f'{path}:{n}: {w}' for n, w in offending_lines(data.decode('utf-8', errors='replace'))]
    assert not found, 'words about how the work was done, not what the project does:\n' + '\n'.join(found)
