"""Sphinx extension: one page per study, generated at every build from ``experiments/*.yaml``.

A page shows the experiment file (its comment says which figures it reproduces and what the
paper found), the commands that run the study and write its report, and the committed report
``reports/results/<study>/`` with its figures, included where it lies (a rerun of the report
script updates the page without an edit). A new experiment file gets its page by itself.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GENERATED = Path(__file__).resolve().parents[1] / "_generated" / "studies"
#: studies whose runs another study's report script reads beside its own: that study's
#: page shows the report
REPORTED_WITH = {"narrow_band_gauss": "narrow_band"}


def studies() -> list[str]:
    return sorted(p.stem for p in (ROOT / "experiments").glob("*.yaml"))


def report_file(study: str) -> Path | None:
    """The committed report of a study: ``report.md``, or the one Markdown file its script
    writes under another name (``narrow_band.md``)."""
    folder = ROOT / "reports" / "results" / study
    pages = sorted(folder.glob("*.md")) if folder.is_dir() else []
    named = [p for p in pages if p.name == "report.md"]
    return (named or pages or [None])[0]


def page(study: str) -> str:
    here = GENERATED
    experiment = os.path.relpath(ROOT / "experiments" / f"{study}.yaml", here)
    lines = [f"# {study}", "",
             f"The experiment file `experiments/{study}.yaml`:", "",
             f"```{{literalinclude}} {experiment}", ":language: yaml", "```", "",
             "Run it and write its report (add `hydra/launcher=local` to run its jobs in "
             "parallel):", "", "```bash", f"python -m sphpf.run +experiment={study}"]
    script = ROOT / "reports" / f"{study}.py"
    other = REPORTED_WITH.get(study)
    if other is not None:
        lines.append(f"python reports/{other}.py multirun/{other}/<date> "
                     f"multirun/{study}/<date>")
    elif script.is_file():
        lines.append(f"python reports/{study}.py multirun/{study}/<date>")
    lines += ["```", ""]
    report = report_file(study)
    if other is not None:
        lines += [f"`reports/{other}.py` reads this study's runs beside the {other} "
                  f"study's, and the {other} study's page shows that report "
                  f"({{doc}}`{other}`)."]
        if report is None:
            return "\n".join(lines) + "\n"
        lines += ["", "A sweep of this study reported on its own (the experiment file's "
                  "header gives its command):", ""]
    if report is None:
        lines += ["No report of this study is committed (it has not been rerun since its "
                  "report script changed)."]
    else:
        shown = report.relative_to(ROOT)
        lines += ["## The committed report", "",
                  f"`{shown}`, written by the report script from the study's result files:",
                  "", f"```{{include}} {os.path.relpath(report, here)}",
                  ":relative-images:", ":heading-offset: 2", "```"]
    return "\n".join(lines) + "\n"


def write_pages(app=None) -> list[Path]:
    GENERATED.mkdir(parents=True, exist_ok=True)
    written = []
    for study in studies():
        path = GENERATED / f"{study}.md"
        text = page(study)
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
        written.append(path)
    for stale in set(GENERATED.glob("*.md")) - set(written):  # a study removed
        stale.unlink()
    return written


def setup(app):
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "version": "1"}
