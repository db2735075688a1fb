"""``report.md``: a title, the table (one row per run), and figures, each followed by the
sentence its script computed from the table."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from sphpf.io import save_figure, write_text


def percent(value: float) -> str:
    return f"{100 * value:+.2f} %"


def agrees(ok: bool, finding: str) -> str:
    """``as the paper's <finding>`` or ``unlike the paper's <finding>``."""
    return f"{'as' if ok else 'unlike'} the paper's {finding}"


class Report:
    """Collects the parts of ``report.md``; :meth:`write` puts it and its figures into
    ``out_dir``."""

    def __init__(self, out_dir: str | Path, title: str, intro: str = ""):
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.parts = [f"# {title}", ""] + ([intro, ""] if intro else [])

    def text(self, text: str) -> None:
        self.parts += [text, ""]

    def table(self, table: pd.DataFrame, floatfmt: str = ".4g") -> None:
        self.parts += [table.to_markdown(index=False, floatfmt=floatfmt), ""]

    def figure(self, figure, name: str, sentence: str) -> None:
        """Save ``figure`` as ``<name>.png`` and show it with its computed sentence."""
        figure.tight_layout()
        save_figure(figure, self.out / f"{name}.png")
        self.parts += [f"![{name}]({name}.png)", "", sentence, ""]

    def write(self) -> Path:
        path = self.out / "report.md"
        write_text(path, "\n".join(self.parts))
        print("\n".join(self.parts))
        print(f"wrote {path}")
        return path
