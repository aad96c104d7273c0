"""The repository's docs stand on their own: nothing points outside it, no link is broken.

A user has the repository only: its docs, README and code comments must not refer to
the project's private specification folder or cite it by section (written here in halves,
so that this file does not match itself; the sections are those of docs/control_law.md),
and every relative Markdown link or image in README.md and
docs/*.md must name a file that exists.
"""

import os
from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE_REFERENCES = ('..' + '/shared', 'shared' + '/spec', 'spec' + ' section')
SCANNED_SUFFIXES = ('.py', '.md', '.yaml', '.sh')
# Not the repository's own files: the virtualenv, colcon's output, run results, caches.
EXCLUDED_PATHS = ('.venv', '.git', 'ros2_ws/build', 'ros2_ws/install', 'ros2_ws/log',
                  'results')
EXCLUDED_NAMES = ('__pycache__', '.pytest_cache', '.hypothesis')

FENCE = re.compile(r'^(```|~~~).*?^\1', re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r'`[^`\n]*`')
INLINE_LINK = re.compile(r'!?\[[^\]\n]*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)')
REFERENCE_LINK = re.compile(r'^\s{0,3}\[[^\]\n]+\]:\s*<?(\S+?)>?(?:\s+"[^"]*")?\s*$',
                            re.MULTILINE)
SCHEME = re.compile(r'^[a-zA-Z][a-zA-Z0-9+.-]*:')


def scanned_files(root):
    """Every file of the repository under ``root`` with a scanned suffix, sorted."""
    excluded = {root / path for path in EXCLUDED_PATHS}
    files = []
    for directory, subdirectories, names in os.walk(root):
        # Pruned in place, so that os.walk never enters the virtualenv or colcon's output.
        subdirectories[:] = [
            name for name in subdirectories
            if name not in EXCLUDED_NAMES and not name.endswith('.egg-info')
            and Path(directory, name) not in excluded]
        files += [Path(directory, name) for name in names if name.endswith(SCANNED_SUFFIXES)]
    return sorted(files)


def outside_references(root):
    """``'path:line: text'`` for every line that refers outside the repository."""
    found = []
    for path in scanned_files(root):
        for number, line in enumerate(path.read_text(errors='replace').splitlines(), 1):
            if any(reference in line.lower() for reference in OUTSIDE_REFERENCES):
                found.append(f'{path.relative_to(root)}:{number}: {line.strip()}')
    return found


def relative_links(markdown):
    """Targets of the Markdown links and images of a document, outside code."""
    text = CODE_SPAN.sub('', FENCE.sub('', markdown))
    targets = INLINE_LINK.findall(text) + REFERENCE_LINK.findall(text)
    return [target for target in targets
            if not SCHEME.match(target) and not target.startswith('#')]


def broken_links(documents):
    """``'document: target'`` for every relative link whose file does not exist."""
    broken = []
    for document in documents:
        for target in relative_links(document.read_text()):
            path = target.split('#', 1)[0]
            if not (document.parent / path).exists():
                broken.append(f'{document.name}: {target}')
    return broken


def _documents(root):
    return [root / 'README.md'] + sorted((root / 'docs').glob('*.md'))


def test_nothing_refers_outside_the_repository():
    found = outside_references(ROOT)
    assert found == [], 'references outside the repository:\n' + '\n'.join(found)


def test_the_scan_covers_docs_readme_and_code():
    names = {path.relative_to(ROOT).as_posix() for path in scanned_files(ROOT)}
    for expected in ('README.md', 'docs/control_law.md', 'scripts/env.sh',
                     'ros2_ws/src/absmc_controller/absmc_controller/backstepping.py',
                     'ros2_ws/src/absmc_bringup/scenarios/paper_sim.yaml'):
        assert expected in names
    assert not any(name.startswith(('.venv/', 'ros2_ws/build/', 'ros2_ws/install/'))
                   for name in names)


def test_every_relative_link_of_readme_and_docs_exists():
    broken = broken_links(_documents(ROOT))
    assert broken == [], 'broken links:\n' + '\n'.join(broken)


def test_readme_and_design_notes_link_the_control_law():
    assert 'docs/control_law.md' in relative_links((ROOT / 'README.md').read_text())
    assert 'control_law.md' in relative_links((ROOT / 'docs' / 'DESIGN_NOTES.md').read_text())


def test_the_checks_find_a_planted_reference_and_a_broken_link(tmp_path):
    (tmp_path / 'docs').mkdir()
    (tmp_path / 'module.py').write_text('"""See ' + OUTSIDE_REFERENCES[1] + '/x.md."""\n')
    (tmp_path / 'module.sh').write_text('# Gains of ' + OUTSIDE_REFERENCES[2].title() + ' 6\n')
    (tmp_path / '.venv').mkdir()
    (tmp_path / '.venv' / 'ignored.py').write_text(OUTSIDE_REFERENCES[0] + '\n')
    assert outside_references(tmp_path) == [
        'module.py:1: """See ' + OUTSIDE_REFERENCES[1] + '/x.md."""',
        'module.sh:1: # Gains of ' + OUTSIDE_REFERENCES[2].title() + ' 6']
    (tmp_path / 'docs' / 'here.md').write_text('exists\n')
    (tmp_path / 'README.md').write_text(
        '[ok](docs/here.md#part) ![gone](docs/missing.png) [web](https://example.org)\n'
        '[anchor](#top) `[code](not/a/link.md)`\n\n```\n[fenced](nor/this.md)\n```\n'
        '[ref]: docs/absent.md\n')
    assert broken_links(_documents(tmp_path)) == [
        'README.md: docs/missing.png', 'README.md: docs/absent.md']
