r"""Every code snippet of docs/*.md and README.md runs, and the output each one quotes is the output checked.

One test per page (parametrised by the page's path, so a failure names it). The
blocks of a page run in order in one namespace, as in a reader's session; each
page starts from a fresh namespace; the working directory is the repository
root. Tracebacks and doctest failures point at the Markdown file and its line
numbers.

Three kinds of block run, in a reader's terms: Python through the public API
(``import regensus as rs``) and shell commands through the ``regensus`` CLI:

- a ```python block is executed; it quotes no output (a comment may explain a
  line, but a number the code prints belongs in a ```pycon block);
- a ```pycon block is a standard-library doctest (``>>>`` / ``...`` prompts,
  the expected output below), run with ELLIPSIS and NORMALIZE_WHITESPACE, so
  the output it quotes is the output the code prints now. Numbers are printed
  with an explicit format (``f"{x:.3f}"``, ``np.round``), so a quoted number
  matches to the precision it is written with;
- a ```console block is a shell session: each ``$ regensus ...`` line (a
  trailing ``\`` continues it) runs through the console entry point
  in-process, and the lines below it, up to the next ``$``, are its output as a
  terminal shows it (stderr's ``warning:``/``error:`` lines, then stdout),
  compared as a doctest's (ELLIPSIS, NORMALIZE_WHITESPACE): a JSON result is
  quoted with ``...`` for the fields left out and the digits not quoted
  (``"power_motor_w": 80.73...``). A command exits 0 unless its quoted output
  has an ``error:`` line.

Nothing else is in a page's namespace: a page may not call helpers of the
tests (``cli(...)`` was one; a reader has no such function), which
:func:`test_no_page_uses_test_helpers` checks. The ```bash blocks (install
steps, long studies) are not run, but every ``regensus`` command in them is
parsed by the real typer app (the command exists, its options and their values
are accepted; :func:`test_shell_commands_parse`), and a quoted refusal
`` `regensus ...` → `error: ...` `` in the prose is run and its message
compared (:func:`test_quoted_messages_are_the_real_ones`). Pages run in a
temporary working folder that links the repository's ``examples/``, so a
relative ``--output out/...`` writes nothing into the checkout.

A block is skipped when the line just before its opening fence is an HTML
comment starting with ``<!-- skip-test``. That is reserved for snippets that
need a running external Dask scheduler, and the test checks that each skipped
block says so (it must mention a scheduler).

Pages executed: every docs/*.md with a ```python or ```pycon block and
README.md. Pages whose quoted outputs are checked (```pycon blocks):
getting-started.md, howto-dask-sweep.md, howto-vehicle.md, power-chain.md and tutorial.md
(PAGES_WITH_CHECKED_OUTPUT). The others (design-studies.md,
howto-own-vehicle.md, howto-road-profile.md, README.md) are executed, but the
numbers in their comments are not checked yet; theory.md and architecture.md
have no runnable blocks.
"""

from __future__ import annotations

import doctest
import io
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
SKIP_MARK = "<!-- skip-test"
FENCES = ("```python", "```pycon", "```console")
SHELL_FENCES = ("```bash", "```sh", "```shell")
DOCTEST_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
PAGES_WITH_CHECKED_OUTPUT = (
    "getting-started.md",
    "howto-dask-sweep.md",
    "howto-vehicle.md",
    "power-chain.md",
    "tutorial.md",
)


@dataclass(frozen=True)
class Block:
    start: int  #: 1-based line number of the first code line
    code: str
    kind: str  #: "python" (executed), "pycon" (a doctest), "console" (CLI session), "bash" (parsed only)
    skipped: bool
    marker: str  #: the line before the fence


def code_blocks(path: Path, fences: tuple[str, ...] = FENCES) -> list[Block]:
    """The ```python, ```pycon and ```console blocks (or those of ``fences``) of a Markdown file, with their line
    numbers and skip marks."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        fence = lines[i].strip()
        if fence in fences:
            j = i + 1
            while j < len(lines) and lines[j].strip() != "```":
                j += 1
            if j == len(lines):
                raise AssertionError(f"{path.name}:{i + 1}: unterminated {fence} block")
            marker = lines[i - 1].strip() if i > 0 else ""
            code = "\n".join(lines[i + 1 : j]) + "\n"
            blocks.append(Block(i + 2, code, fence[3:], marker.startswith(SKIP_MARK), marker))
            i = j
        i += 1
    return blocks


def console_session(code: str) -> list[tuple[int, str, str]]:
    """The ``(line offset, command, quoted output)`` of each ``$ `` command of a ```console block."""
    out: list[tuple[int, str, str]] = []
    lines = code.splitlines()
    i = 0
    while i < len(lines):
        if not lines[i].startswith("$ "):
            if lines[i].strip():
                raise AssertionError(f"line {i + 1} of a console block is output without a `$ ` command above it")
            i += 1
            continue
        start, command = i, lines[i][2:]
        while command.endswith("\\") and i + 1 < len(lines):
            i += 1
            command = command[:-1] + " " + lines[i].strip()
        i += 1
        want = []
        while i < len(lines) and not lines[i].startswith("$ "):
            want.append(lines[i])
            i += 1
        out.append((start, command, "\n".join(want).strip() + "\n"))
    return out


def run_console(command: str) -> tuple[int, str]:
    """Run the shell line ``regensus ARGS`` through the console entry point in-process: (exit code, what a
    terminal shows: stderr, then stdout)."""
    from cli_helpers import run_main

    words = shlex.split(command, comments=True)
    if not words or words[0] != "regensus":
        raise AssertionError(f"a console block runs regensus commands only, got `{command}`")
    code, out, err = run_main(words[1:])
    return code, err + out


def check_console(code: str, where: str, start: int) -> None:
    """Run each command of a ```console block and compare its output with the quoted one (doctest rules)."""
    checker = doctest.OutputChecker()
    for offset, command, want in console_session(code):
        got_code, got = run_console(command)
        line = f"{where}:{start + offset}"
        expects_error = any(ln.startswith("error:") for ln in want.splitlines())
        assert (got_code != 0) == expects_error, f"{line}: `{command}` exited {got_code}\n{got}"
        assert checker.check_output(want, got, DOCTEST_FLAGS), (
            f"{line}: `{command}` printed\n{got}\nbut the page quotes\n{want}"
        )


def _pages_with_code() -> list[Path]:
    return [p for p in PAGES if code_blocks(p)]


def test_pages_are_found():
    names = {p.name for p in PAGES}
    assert {"README.md", "index.md", "tutorial.md", "getting-started.md"} <= names
    assert len(_pages_with_code()) >= 6


def test_every_page_is_in_the_index():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    missing = [p.name for p in PAGES if p.parent.name == "docs" and p.name != "index.md" and f"({p.name})" not in index]
    assert not missing, f"docs/index.md does not link {missing}"


@pytest.mark.parametrize("name", PAGES_WITH_CHECKED_OUTPUT)
def test_pages_quote_checked_output(name):
    # a page of PAGES_WITH_CHECKED_OUTPUT has doctests, and each of its doctests expects some output (as each
    # command of a console session, checked by console_session and check_console)
    blocks = [b for b in code_blocks(ROOT / "docs" / name) if b.kind == "pycon"]
    assert blocks, f"docs/{name} has no ```pycon block"
    for b in code_blocks(ROOT / "docs" / name):
        if b.kind == "console":
            assert all(want.strip() for _, _, want in console_session(b.code)), f"docs/{name}:{b.start}"
    for b in blocks:
        examples = doctest.DocTestParser().get_examples(b.code)
        assert examples, f"docs/{name}:{b.start}: a ```pycon block without >>> prompts"
        assert any(e.want for e in examples), f"docs/{name}:{b.start}: a ```pycon block that checks no output"


def test_console_blocks_are_checked():
    # the console runner's own behaviour: a quoted refusal and a JSON result with fields left out match; a wrong
    # number, a wrong message and an unexpected exit code do not
    check_console("$ regensus modes --preset no_such_preset\nerror: unknown preset ...\n", "self", 1)
    check_console('$ regensus modes --preset li2019_car --json\n{"preset": "li2019_car", ...}\n', "self", 1)
    check_console(
        '$ regensus modes \\\n    --json\n{..., "natural_frequencies_hz": [1.242..., 11.649...], ...}\n', "self", 1
    )
    for wrong in (
        '$ regensus modes --json\n{..., "natural_frequencies_hz": [1.3..., ...}\n',  # a wrong number
        "$ regensus modes --preset no_such_preset\nerror: no such thing\n",  # a wrong message
        "$ regensus modes --preset no_such_preset\n...\n",  # a refusal quoted as if it were a result
        "$ regensus modes --json\nerror: ...\n",  # a result quoted as a refusal
    ):
        with pytest.raises(AssertionError):
            check_console(wrong, "self", 1)
    with pytest.raises(AssertionError, match="regensus commands only"):
        check_console("$ ls\n", "self", 1)


def test_no_page_uses_test_helpers():
    # `cli(...)` was the tests' own function: a reader who copies a snippet has no such thing (NameError)
    bad = [
        f"{p.relative_to(ROOT)}:{b.start}"
        for p in PAGES
        for b in code_blocks(p, FENCES + SHELL_FENCES)
        if re.search(r"(?<![\w.])cli\(", b.code)
    ]
    assert not bad, f"code blocks call cli(...), which only the tests define: {bad}"


@pytest.mark.parametrize("page", _pages_with_code(), ids=lambda p: str(p.relative_to(ROOT)))
def test_code_blocks_run(page, monkeypatch, tmp_path):
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    monkeypatch.chdir(tmp_path)  # a reader's folder with the examples: relative outputs stay out of the checkout
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("COLUMNS", "120")
    name = str(page.relative_to(ROOT))
    namespace: dict = {"__name__": f"docs_snippet_{page.stem.replace('-', '_')}"}
    parser = doctest.DocTestParser()
    ran = 0
    for block in code_blocks(page):
        if block.skipped:
            assert "scheduler" in (block.marker + block.code).lower(), (
                f"{name}:{block.start}: <!-- skip-test --> is only for snippets that need a running external "
                "Dask scheduler; say so in the marker"
            )
            continue
        if block.kind == "console":
            check_console(block.code, name, block.start)
        elif block.kind == "python":
            # pad with blank lines so that tracebacks show the Markdown file's own line numbers
            code = "\n" * (block.start - 1) + block.code
            exec(compile(code, name, "exec"), namespace)
        else:
            test = parser.get_doctest(block.code, namespace, f"{name}:{block.start}", name, block.start - 1)
            report = io.StringIO()
            runner = doctest.DocTestRunner(optionflags=DOCTEST_FLAGS)
            result = runner.run(test, out=report.write, clear_globs=False)
            namespace.update(test.globs)  # DocTest works on a copy: keep its names for the next blocks
            assert result.failed == 0, f"{name}:{block.start}: quoted output differs\n{report.getvalue()}"
        ran += 1
    assert ran > 0, f"{name}: every block is skipped"


def shell_commands(path: Path) -> list[tuple[int, list[str]]]:
    """``(line, words)`` of every ``regensus`` command of the ```bash (and ```console) blocks of a page, comments
    and continuation lines joined."""
    out = []
    for b in code_blocks(path, SHELL_FENCES + ("```console",)):
        lines = b.code.splitlines()
        i = 0
        while i < len(lines):
            start, line = i, lines[i]
            while line.rstrip().endswith("\\") and i + 1 < len(lines):
                i += 1
                line = line.rstrip()[:-1] + " " + lines[i].strip()
            i += 1
            text = line[2:] if line.startswith("$ ") else line
            try:
                words = shlex.split(text, comments=True)
            except ValueError:
                continue  # not a command (a quoted output line of a console block)
            if b.kind == "console" and not line.startswith("$ "):
                continue
            if words and Path(words[0]).name == "regensus":
                out.append((b.start + start, words[1:]))
    return out


def parse_command(words: list[str]) -> str:
    """'' if the real typer app accepts ``regensus WORDS`` (the command exists, the options and their values
    parse), else click's message. Nothing runs: the command's context is made, not invoked."""
    import typer.main

    from regensus.cli import app

    cmd = typer.main.get_command(app)
    path = ["regensus"]
    args = list(words)
    while hasattr(cmd, "commands") and args and not args[0].startswith("-"):
        if args[0] not in cmd.commands:
            return f"no command '{' '.join(path[1:] + [args[0]])}'"
        path.append(args[0])
        cmd, args = cmd.commands[args[0]], args[1:]
    try:
        cmd.make_context(" ".join(path), args)
    except Exception as e:  # typer's copy of click: its UsageError, BadParameter, and Exit for --help
        if type(e).__name__ == "Exit" and getattr(e, "exit_code", 1) == 0:
            return ""
        fmt = getattr(e, "format_message", None)
        return fmt() if fmt else f"{type(e).__name__}: {e}"
    return ""


def test_shell_commands_parse():
    # every `regensus ...` line of every page's shell blocks names a real command with options it takes
    found = [(p, line, words) for p in PAGES for line, words in shell_commands(p)]
    assert len(found) >= 60, len(found)
    bad = [
        f"{p.relative_to(ROOT)}:{line}: regensus {shlex.join(w)}: {msg}"
        for p, line, w in found
        if (msg := parse_command(w))
    ]
    assert not bad, "\n".join(bad)


def test_shell_parse_refuses_what_the_cli_refuses():
    # the parser the test above uses is the CLI's: an unknown option or command, a bad number, a missing value
    assert parse_command(["modes", "--preset", "li2019_car", "--json"]) == ""
    assert parse_command(["study", "laws", "--help"]) == ""
    for words in (["modes", "--no-such"], ["no-such-command"], ["harmonic", "--frequency", "x"], ["run", "--set"]):
        assert parse_command(words), words


#: a refusal quoted in the prose: `regensus ARGS` → `error: MESSAGE` (… or (...) for a part left out)
QUOTED_MESSAGE = re.compile(r"`(regensus [^`]+)`\s*→\s*`((?:error|warning): [^`]+)`")


def _message_matches(quoted: str, got: str) -> bool:
    want = quoted.replace("(...)", "...").replace("…", "...")
    return doctest.OutputChecker().check_output(want + "\n", got + "\n", DOCTEST_FLAGS)


def test_quoted_messages_are_the_real_ones(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    quoted = [
        (p, m.group(1), m.group(2)) for p in PAGES for m in QUOTED_MESSAGE.finditer(p.read_text(encoding="utf-8"))
    ]
    assert any(p.name == "README.md" for p, _, _ in quoted), "README.md quotes no refusal any more"
    for p, command, message in quoted:
        code, got = run_console(command)
        lines = [ln for ln in got.splitlines() if ln.startswith(message.split(":", 1)[0] + ":")]
        assert any(_message_matches(message, ln) for ln in lines), (
            f"{p.relative_to(ROOT)}: `{command}` quotes `{message}`, the CLI prints {lines}"
        )
        if message.startswith("error:"):
            assert code == 2, (command, code)


def test_quoted_message_check_can_fail():
    assert _message_matches("error: m_s = -1.0 is invalid: must be (...)", "error: m_s = -1.0 is invalid: must be x")
    assert not _message_matches(
        "error: m_s = -1.0 is invalid: input should be greater than 0 (...)",
        "error: m_s = -1.0 is invalid: must be in [0.001, 100000] kg",
    )
