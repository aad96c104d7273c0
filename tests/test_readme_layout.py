"""The README's Layout section cannot go stale: it names what exists, and only that.

The section's code block lists top-level folders (``scripts/``, ``docs/``, ...) and, under
``ros2_ws/src/``, one entry per package, each followed by its modules. An entry is the line
that starts with its folder and the more indented lines after it. Every file or folder name
in an entry (``plant.py``, ``env.sh``, ``faults/``) must exist under that entry's folder (a
package's ``.py`` names under ``ros2_ws/src/<pkg>/<pkg>/``, its folders under
``ros2_ws/src/<pkg>/``), and every package, every package module but ``__init__.py``, every
``docs/*.md`` and every file or folder of ``scripts/`` must be named in its entry. The
Documentation section links every ``docs/*.md``.
"""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = 'ros2_ws/src/'
SECTION = re.compile(r'^## Layout\n(.*?)(?=^## |\Z)', re.MULTILINE | re.DOTALL)
BLOCK = re.compile(r'^```[^\n]*\n(.*?)^```', re.MULTILINE | re.DOTALL)
ENTRY = re.compile(r'^( {0,2})([\w.-]+(?:/[\w.-]+)*/)(?:\s|$)')
NAME = re.compile(r'(?<![\w./-])([\w-]+(?:\.(?:py|sh|md|xml|json|yaml)|/))(?![\w/-])')
IGNORED = ('__pycache__',)


def layout_entries(readme_text):
    """``{folder: text}`` of the Layout block: top-level folders and ``ros2_ws/src/<pkg>/``."""
    section = SECTION.search(readme_text)
    assert section, 'README.md has no "## Layout" section'
    block = BLOCK.search(section.group(1))
    assert block, 'the Layout section has no code block'
    entries = {}
    top = current = None
    for line in block.group(1).splitlines():
        match = ENTRY.match(line)
        if match:
            indent, folder = match.groups()
            if indent:
                assert top == PACKAGES, f'an indented entry outside {PACKAGES}: {line!r}'
                current = PACKAGES + folder
            else:
                top = current = folder
            entries[current] = line[match.end(2):]
        elif current is not None:
            entries[current] += '\n' + line
    return entries


def named(text):
    """The file (``x.py``) and folder (``x/``) names an entry's text mentions."""
    return set(NAME.findall(text))


def _where(root, folder, name):
    if folder.startswith(PACKAGES) and folder != PACKAGES and name.endswith('.py'):
        package = folder[len(PACKAGES):].rstrip('/')
        return root / folder / package / name
    return root / folder / name


def missing_names(root, entries):
    """``'folder: name'`` for every folder and name the Layout gives that does not exist."""
    missing = [folder for folder in entries if not (root / folder).is_dir()]
    for folder, text in entries.items():
        missing += [f'{folder}: {name}' for name in sorted(named(text))
                    if not _where(root, folder, name).exists()]
    return missing


def unnamed(root, entries):
    """``'folder: name'`` for every package, module, doc and script the Layout leaves out."""
    left_out = []
    packages = sorted(path.parent.name for path in (root / PACKAGES).glob('*/package.xml'))
    for package in packages:
        folder = f'{PACKAGES}{package}/'
        if folder not in entries:
            left_out.append(folder)
            continue
        modules = sorted(path.name for path in (root / folder / package).glob('*.py')
                         if path.name != '__init__.py')
        left_out += [f'{folder}: {module}' for module in modules
                     if module not in named(entries[folder])]
    required = {'docs/': sorted(path.name for path in (root / 'docs').glob('*.md')),
                'scripts/': sorted(path.name + ('/' if path.is_dir() else '')
                                   for path in (root / 'scripts').iterdir()
                                   if path.name not in IGNORED)}
    for folder, names in required.items():
        given = named(entries.get(folder, ''))
        left_out += [f'{folder}: {name}' for name in names if name not in given]
    return left_out


def test_everything_the_layout_names_exists():
    missing = missing_names(ROOT, layout_entries((ROOT / 'README.md').read_text()))
    assert missing == [], ("README.md's Layout names what does not exist (renamed or "
                           'removed? update the section):\n' + '\n'.join(missing))


def test_the_layout_names_every_package_module_doc_and_script():
    left_out = unnamed(ROOT, layout_entries((ROOT / 'README.md').read_text()))
    assert left_out == [], ("README.md's Layout leaves out (add each to its entry):\n"
                            + '\n'.join(left_out))


def test_the_layout_has_an_entry_for_every_package_and_the_main_folders():
    entries = layout_entries((ROOT / 'README.md').read_text())
    for folder in ('ros2_ws/src/', 'ros2_ws/src/arm_sim/', 'scripts/', 'docs/', 'tests/'):
        assert folder in entries
    assert 'plant.py' in named(entries['ros2_ws/src/arm_sim/'])
    assert 'env.sh' in named(entries['scripts/'])


def test_the_documentation_map_links_every_doc():
    text = (ROOT / 'README.md').read_text()
    section = re.search(r'^## Documentation\n(.*?)(?=^## |\Z)', text, re.MULTILINE | re.DOTALL)
    assert section, 'README.md has no "## Documentation" section'
    linked = set(re.findall(r'\]\((docs/[\w.-]+\.md)\)', section.group(1)))
    docs = {path.relative_to(ROOT).as_posix() for path in (ROOT / 'docs').glob('*.md')}
    assert sorted(docs - linked) == [], "docs/*.md not in README's Documentation map"


def test_the_checks_find_a_planted_omission_and_a_stale_name(tmp_path):
    module_folder = tmp_path / 'ros2_ws' / 'src' / 'pkg_a' / 'pkg_a'
    module_folder.mkdir(parents=True)
    (module_folder.parent / 'package.xml').write_text('<package/>\n')
    (module_folder.parent / 'data').mkdir()
    for name in ('__init__.py', 'kept.py', 'new.py'):
        (module_folder / name).write_text('')
    (tmp_path / 'ros2_ws' / 'src' / 'pkg_b').mkdir()
    (tmp_path / 'ros2_ws' / 'src' / 'pkg_b' / 'package.xml').write_text('<package/>\n')
    (tmp_path / 'docs').mkdir()
    (tmp_path / 'docs' / 'here.md').write_text('')
    (tmp_path / 'docs' / 'unlisted.md').write_text('')
    (tmp_path / 'scripts' / 'tool').mkdir(parents=True)
    (tmp_path / 'scripts' / 'run.sh').write_text('')
    readme = ('# x\n\n## Layout\n\n```\nros2_ws/src/   packages\n'
              '  pkg_a/       data/, kept.py (sat / sgn: not names),\n'
              '               gone.py, and a README.md of its own\n'
              'scripts/       run.sh, tool/, old.sh\ndocs/          here.md\n'
              'nowhere/       a folder that is not there\n```\n\n## Next\n\ngone.md\n')
    entries = layout_entries(readme)
    assert sorted(entries) == ['docs/', 'nowhere/', 'ros2_ws/src/', 'ros2_ws/src/pkg_a/',
                               'scripts/']
    assert named(entries['ros2_ws/src/pkg_a/']) == {
        'data/', 'kept.py', 'gone.py', 'README.md'}
    assert missing_names(tmp_path, entries) == [
        'nowhere/', 'ros2_ws/src/pkg_a/: README.md', 'ros2_ws/src/pkg_a/: gone.py',
        'scripts/: old.sh']
    assert unnamed(tmp_path, entries) == [
        'ros2_ws/src/pkg_a/: new.py', 'ros2_ws/src/pkg_b/', 'docs/: unlisted.md']
