"""The glossary covers every symbol (the snippets of every page run in test_docs_snippets.py)."""

from pathlib import Path

import regensus as rs
from regensus.parameters.suspension import parameter_names

ROOT = Path(__file__).resolve().parents[1]


def test_nomenclature_lists_every_symbol():
    text = (ROOT / "docs" / "nomenclature.md").read_text(encoding="utf-8")
    from regensus.parameters.electrical import electrical_names

    missing = [n for n in [*parameter_names(), *electrical_names(), *rs.OUTPUTS] if f"`{n}`" not in text]
    assert not missing, f"docs/nomenclature.md lacks {missing}"


# --- the README's claims about the CLI, checked against the real typer app -----------------------------------

import re  # noqa: E402

README = ROOT / "README.md"


def cli_commands() -> dict[str, set[str]]:
    """Every command of the real typer app (``study laws`` for a group's) -> the option flags it takes."""
    import typer.main

    from regensus.cli import app

    out: dict[str, set[str]] = {}

    def walk(cmd, path: list[str]) -> None:
        if hasattr(cmd, "commands"):
            for name, sub in cmd.commands.items():
                walk(sub, [*path, name])
        else:
            out[" ".join(path)] = {o for p in cmd.params for o in getattr(p, "opts", [])}

    walk(typer.main.get_command(app), [])
    return out


def readme_option_lists(text: str) -> dict[str, set[str]]:
    """The README's statement of which commands take --preset and --set: {"both", "preset only", "neither"}."""
    flat = " ".join(text.split())
    m = re.search(
        r"`--preset NAME` and `--set NAME=VALUE` \(repeatable\) are taken by (.*?); (.*?) takes? `--preset` only; "
        r"(.*?) take neither",
        flat,
    )
    assert m, "README.md no longer states which commands take --preset and --set in the form this test reads"
    return {k: set(re.findall(r"`([a-z][a-z -]*)`", g)) for k, g in zip(("both", "preset only", "neither"), m.groups())}


def test_readme_says_which_commands_take_preset_and_set():
    commands = cli_commands()
    assert len(commands) >= 19, sorted(commands)
    real = {"both": set(), "preset only": set(), "neither": set(), "set only": set()}
    for name, opts in commands.items():
        kind = {
            (True, True): "both",
            (True, False): "preset only",
            (False, False): "neither",
            (False, True): "set only",
        }
        real[kind[("--preset" in opts, "--set" in opts)]].add(name)
    stated = readme_option_lists(README.read_text(encoding="utf-8"))
    assert not real["set only"], f"--set without --preset: {real['set only']} (the README has no such list)"
    for k in stated:
        assert stated[k] == real[k], f"README: commands that take {k}: says {sorted(stated[k])}, are {sorted(real[k])}"
    # "Every command has --help and --json" (--help is click's own, on every command)
    assert all("--json" in opts for opts in commands.values()), [n for n, o in commands.items() if "--json" not in o]


def test_readme_option_check_can_fail():
    # the statement as the README had it before (every command takes --preset and --set) is not the app's
    wrong = (
        "`--preset NAME` and `--set NAME=VALUE` (repeatable) are taken by `run`, `modes`; `study laws` takes "
        "`--preset` only; `presets` take neither"
    )
    stated = readme_option_lists(wrong)
    assert stated["both"] == {"run", "modes"} and stated["neither"] == {"presets"}
    commands = cli_commands()
    assert "--preset" not in commands["run"] and "--set" in commands["modes"]


def test_readme_timing_of_the_default_study():
    # the README quotes the default study's analyses at "about X s once the kernels are compiled", checked here
    # within the factor of 10 it states (a shared 2-core machine's load): the second of two runs, compiled
    import time

    from regensus.studies.scenario import run_study

    flat = " ".join(README.read_text(encoding="utf-8").split())
    m = re.search(
        r"its analyses take about ([0-9.]+) s once the kernels are compiled .*? within a factor of (\d+)", flat
    )
    assert m, "README.md no longer quotes the default study's time in the form this test reads"
    quoted, factor = float(m.group(1)), float(m.group(2))
    run_study()
    t0 = time.perf_counter()
    result = run_study()
    elapsed = time.perf_counter() - t0
    assert quoted / factor <= result.elapsed_s <= elapsed <= quoted * factor, (quoted, result.elapsed_s, elapsed)
    # the README quotes no other timing: each number of seconds or minutes in it is this one
    others = [t for t in re.findall(r"\b([0-9][0-9.,–-]*)\s*(?:s|min|minutes|seconds)\b", flat) if t != m.group(1)]
    assert not others, f"README.md quotes timings no test checks: {others}"
