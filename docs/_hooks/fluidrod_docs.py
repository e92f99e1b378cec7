"""MkDocs hooks of fluidrod's site: the benchmark reports as pages, the CLI reference
from the parser and the JSON keys from the commands themselves (so neither can drift
from the code)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import tempfile
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]

#: the commands whose --json output the file-formats page lists (quick ones)
JSON_EXAMPLES = {
    "fluidrod show": ["show", "paper-curved", "--json"],
    "fluidrod shape": ["shape", "paper-curved", "--pressure", "0,6bar", "--json"],
    "fluidrod insert": ["insert", "paper-curved", "--steps", "3", "--json"],
    "fluidrod cochlea show": ["cochlea", "show", "paper-basal-turn", "--json"],
    "fluidrod design": ["design", "paper-basal-turn", "--json"],
    "fluidrod contact": [
        "contact", "synth-curved-a5.7", "--free-length", "50%", "--pressure", "1bar", "--json",
    ],
}  # fmt: skip


def on_files(files, config):
    """The benchmark reports (benchmarks/*.md) become pages under benchmarks/."""
    for path in sorted((ROOT / "benchmarks").glob("*.md")):
        files.append(
            File(
                f"benchmarks/{path.name}",
                src_dir=str(ROOT),
                dest_dir=config["site_dir"],
                use_directory_urls=config["use_directory_urls"],
            )
        )
    return files


def on_page_markdown(markdown, page, config, files):
    """Links into ../benchmarks/ (right on GitHub) point at the benchmark pages; the
    placeholders of the generated pages are filled."""
    if not page.file.src_uri.startswith("benchmarks/"):
        markdown = markdown.replace("](../benchmarks/", "](benchmarks/")
    if "<!-- cli-reference -->" in markdown:
        markdown = markdown.replace("<!-- cli-reference -->", _cli_reference())
    if "<!-- json-keys -->" in markdown:
        markdown = markdown.replace("<!-- json-keys -->", _json_keys())
    if "<!-- design-example -->" in markdown:
        markdown = markdown.replace("<!-- design-example -->", _design_example())
    if "<!-- plan-csv -->" in markdown:
        markdown = markdown.replace("<!-- plan-csv -->", _plan_columns())
    if "<!-- run: " in markdown:
        markdown = run_commands(markdown)
    return markdown


#: ``<!-- run: fluidrod ARGS -->``: a command the page shows with its output
RUN = re.compile(r"<!-- run: fluidrod (.*?) -->")


def run_commands(markdown: str) -> str:
    """Each ``<!-- run: fluidrod ARGS -->`` of a page replaced by the command and what it
    printed, all of the page's commands run in order in one fresh folder (the project's
    ``examples/`` linked into it), so that the page shows what a user sees and the build
    fails when a command does (exit code other than 0)."""
    import shlex

    from fluidrod.apps.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "examples").symlink_to(ROOT / "examples")
        cwd = os.getcwd()
        os.chdir(tmp)
        try:

            def replace(match: re.Match) -> str:
                argv = shlex.split(match.group(1))
                out = io.StringIO()
                with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                    code = main(argv)
                if code != 0:
                    raise RuntimeError(f"docs: fluidrod {match.group(1)} exited {code}: {out.getvalue()}")
                text = out.getvalue().rstrip()
                return f"```console\n$ fluidrod {match.group(1)}\n{text}\n```"

            return RUN.sub(replace, markdown)
        finally:
            os.chdir(cwd)


def _parsers():
    """(command, parser) for every command and sub-command, depth first."""
    import argparse

    from fluidrod.apps.cli import build_parser

    def walk(name, parser):
        yield name, parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub, subparser in action.choices.items():
                    yield from walk(f"{name} {sub}", subparser)

    yield from walk("fluidrod", build_parser())


def _cli_reference() -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps the help at the terminal's width
    parts = []
    for name, parser in _parsers():
        parser.prog = name
        parts.append(f"## `{name}`\n\n```text\n{parser.format_help().rstrip()}\n```\n")
    return "\n".join(parts)


def _keys(data, prefix="") -> list[str]:
    """Dotted key paths of a JSON document (a list's items as ``[]``, first item)."""
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out.append(f"{prefix}{k}")
            out += _keys(v, f"{prefix}{k}.")
    elif isinstance(data, list) and data and isinstance(data[0], (dict, list)):
        out += _keys(data[0], f"{prefix[:-1]}[].")
    return out


def _json_keys() -> str:
    from fluidrod.apps.cli import main

    parts = []
    with tempfile.TemporaryDirectory() as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            for title, argv in JSON_EXAMPLES.items():
                buffer = io.StringIO()
                with contextlib.redirect_stdout(buffer):
                    code = main(argv)
                if code != 0:
                    raise RuntimeError(f"docs: fluidrod {' '.join(argv)} exited {code}")
                keys = _keys(json.loads(buffer.getvalue()))
                listing = "\n".join(f"- `{k}`" for k in keys)
                parts.append(f"### `{title}`\n\n`fluidrod {' '.join(argv)}`:\n\n{listing}\n")
        finally:
            os.chdir(cwd)
    return "\n".join(parts)


def _design_example() -> str:
    """The built-in paper-curved's design file, its tables cut to their first lines."""
    import fluidrod as fr

    lines, cut = [], False
    for line in fr.design_to_toml(fr.load_design("paper-curved"), record=False).splitlines():
        if line.startswith("    "):
            if not cut:
                lines += [line, "    # ... (the table goes on, six values a line)"]
            cut = True
            continue
        cut = False
        lines.append(line)
    return "```toml\n" + "\n".join(lines) + "\n```\n"


def _plan_columns() -> str:
    import fluidrod as fr

    plan = fr.plan_insertion(
        fr.load_design("paper-curved"), fr.get_anatomy("paper-basal-turn"), steps=2
    )
    header, _ = plan.csv_rows()
    return "\n".join(f"- `{name}`" for name in header) + "\n"
