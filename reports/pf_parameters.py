"""Report of study ``pf_parameters`` (paper Fig. 25): the dendrite against the anisotropy mode,
gamma0, the latent heat K and the undercooling.

    python reports/pf_parameters.py multirun/pf_parameters/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

from sphpf.report import (
    DENDRITE_COLUMNS,
    Report,
    agrees,
    contour_overlay,
    latest,
    read_runs,
    shown,
    subplots,
)

KEYS = ["model.mode", "model.gamma0", "model.latent_heat", "model.undercooling"]


def trend(done, key, column):
    """(first, last) of ``column`` averaged over the runs at the smallest and largest ``key``."""
    means = done.groupby(key)[column].mean()
    return means.iloc[0], means.iloc[-1], means.index[0], means.index[-1]


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs).sort_values(KEYS)
    report = Report(dirs[0], "Phase-field parameters (paper Fig. 25)", "One row per run.")
    report.table(shown(table, DENDRITE_COLUMNS))
    done = table[table["status"] == "completed"]
    solid = latest(done, "solid")
    figure, axes = subplots(size=(6.5, 5.5))
    base = done.drop_duplicates("model.mode")
    contour_overlay(axes[0, 0], list(base["result"]),
                    [f"mode {m:g}, gamma0 {g:g}, K {k:g}" for m, g, k in
                     base[KEYS[:3]].to_numpy()], "one run per mode")
    right = int((done["arms"] == done["model.mode"]).sum())
    report.figure(figure, "modes", f"{right} of {len(done)} runs grow as many arms as their "
                  f"mode, {agrees(right == len(done), 'Fig. 25 (mode arms for modes 4-10)')}.")
    figure, axes = subplots(1, 3, size=(4.5, 4.0))
    sentences = []
    for ax, key, sign, claim in zip(axes[0], KEYS[1:], (0, -1, 1),
                                    ("", "(a larger K slows the solidification)",
                                     "(a larger undercooling speeds it up)"), strict=True):
        means = done.groupby(key)[solid].mean()
        ax.plot(means.index, means.values, "o-")
        ax.set_xlabel(key)
        ax.set_ylabel(f"mean {solid}")
        ax.grid(True, alpha=0.3)
        if len(means) > 1:
            low, high = means.iloc[0], means.iloc[-1]
            text = f"{key} {means.index[0]:g} -> {means.index[-1]:g} takes the mean {solid} " \
                   f"from {low:.4g} to {high:.4g}"
            if sign:
                text += ", " + agrees((high - low) * sign > 0, "finding " + claim)
            sentences.append(text)
    report.figure(figure, "parameters", ("; ".join(sentences) or
                                         "No parameter but the mode varies in this sweep") + ".")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
