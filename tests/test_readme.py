"""The README's command lines work as written: after its set-up a bare ``evdiff`` is on
the PATH, and every ``evdiff <command>`` it shows exists with the flags it uses (read from
the typer app's click command tree; nothing is simulated)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import typer

from evdiff.cli import app

README = Path(__file__).resolve().parents[1] / "README.md"


def _bash_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def _evdiff_calls(block: str):
    """(line, argv after 'evdiff') of every evdiff call in a shell block."""
    for line in block.splitlines():
        code = line.split("  #", 1)[0].split(" # ", 1)[0]
        for part in re.split(r"&&|\|\||;|\|", code):
            words = shlex.split(part.replace("[", " ").replace("]", " "))
            if words and words[0] in ("evdiff", ".venv/bin/evdiff"):
                yield line, words


def test_readme_commands_exist_with_their_flags():
    """Each evdiff command the README shows is a command of the app, and each --flag it
    passes is an option of that command (or of evdiff itself before the command); a
    renamed flag or command fails here."""
    group = typer.main.get_command(app)
    top = {o for p in group.params for o in (*p.opts, *p.secondary_opts)}
    calls = [c for b in _bash_blocks(README.read_text()) for c in _evdiff_calls(b)]
    assert len(calls) > 20  # the README's blocks were found
    for line, words in calls:
        rest = words[1:]
        flags_before = [w for w in rest if w.startswith("--")] if not any(
            w in group.commands for w in rest) else []
        if flags_before:  # evdiff --version
            assert set(flags_before) <= top, line
            continue
        name = rest[0]
        assert name in group.commands, f"README: no command 'evdiff {name}': {line}"
        cmd = group.commands[name]
        opts = {o for p in cmd.params for o in (*p.opts, *p.secondary_opts)} | {"--help"}
        for w in rest[1:]:
            if w.startswith("--"):
                flag = w.split("=", 1)[0]
                assert flag in opts, f"README: 'evdiff {name}' has no option {flag}: {line}"


def test_readme_setup_puts_a_bare_evdiff_on_the_path():
    """The blocks call a bare ``evdiff``; that works only if the set-up (the first block)
    activates the environment it installs into."""
    blocks = _bash_blocks(README.read_text())
    bare = [w for b in blocks for _, w in _evdiff_calls(b) if w[0] == "evdiff"]
    assert bare
    setup = blocks[0]
    assert "python3 -m venv .venv" in setup and "source .venv/bin/activate" in setup
    assert setup.index("source .venv/bin/activate") < setup.index("pip install")
