"""Printing and plotting the prediction-error tables (the paper's Tables IV and its ablation)."""

from __future__ import annotations

from pathlib import Path

PAPER_MOGAN_E1 = {1: 0.000, 2: 0.008, 3: 0.022, 4: 0.043, 5: 0.063, 6: 0.085, 7: 0.093, 8: 0.109, 9: 0.126,
                  10: 0.141, 11: 0.134, 12: 0.123, 13: 0.092, 14: 0.108}
PAPER_MOGAN_E3 = {1: 0.010, 2: 0.099, 3: 0.149, 4: 0.177, 5: 0.177, 6: 0.184, 7: 0.240, 8: 0.145, 9: 0.185,
                  10: 0.231, 11: 0.306, 12: 0.322, 13: 0.330, 14: 0.252}


def table_text(title: str, tables: dict[str, dict[int, dict[str, float]]], paper: bool = False) -> str:
    """A fixed-width table: one row per tower size, E1/E2/E3 for each model side by side, then the
    data's floor of E1 (where measured) and the paper's figures."""
    models = list(tables)
    sizes = sorted({k for t in tables.values() for k in t})
    head = f"{'size':>4} " + " ".join(f"{m + ' E1':>10} {m + ' E2':>10} {m + ' E3':>10} {'n':>5}" for m in models)
    floor = {k: v.get("floor_dm") for t in tables.values() for k, v in t.items() if v.get("floor_dm") is not None}
    if floor:
        head += f" {'floor E1':>9}"
    if paper:
        head += f" {'paper E1':>9} {'paper E3':>9}"
    lines = [title, head]
    for k in sizes:
        row = f"{k:>4} "
        for m in models:
            v = tables[m].get(k)
            if v is None:
                row += " " * 44
                continue
            e1 = "-" if v["e1_dm"] is None else f"{v['e1_dm']:.3f}"
            e2 = "-" if v["e2_dm"] is None else f"{v['e2_dm']:.3f}"
            row += f"{e1:>10} {e2:>10} {v['e3']:>10.3f} {v['n']:>5} "
        if floor:
            row += f"{floor[k]:>9.3f} " if k in floor else " " * 10
        if paper:
            row += f"{PAPER_MOGAN_E1.get(k, float('nan')):>9.3f} {PAPER_MOGAN_E3.get(k, float('nan')):>9.3f}"
        lines.append(row.rstrip())
    return "\n".join(lines)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> None:
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)


def plot_tables(path: str | Path, panels: dict[str, dict[str, dict[int, dict[str, float]]]]) -> None:
    """One row of E1/E2/E3-against-size plots per panel (linear, bridge)."""
    fig, axes = _pyplot().subplots(len(panels), 3, figsize=(12, 3.4 * len(panels)), squeeze=False)
    for row, (title, tables) in enumerate(panels.items()):
        for col, (key, label) in enumerate((("e1_dm", "E1 error (dm)"), ("e2_dm", "E2 error (dm)"), ("e3", "E3 error"))):
            ax = axes[row][col]
            for name, t in tables.items():
                ks = [k for k in sorted(t) if t[k][key] is not None]
                ax.plot(ks, [t[k][key] for k in ks], marker="o", label=name)
            if title == "linear" and key in ("e1_dm", "e3"):
                ref = PAPER_MOGAN_E1 if key == "e1_dm" else PAPER_MOGAN_E3
                ax.plot(list(ref), list(ref.values()), "k--", label="paper MOGAN")
            ax.set_xlabel("tower size")
            ax.set_title(f"{title}: {label}")
            ax.legend(fontsize=7)
    _save(fig, path)


def plot_curve(path: str | Path, rows: dict[str, dict[str, dict]]) -> None:
    """Learning curve: E1 by size on the fixed test set, one line per training-set size."""
    fig, ax = _pyplot().subplots(figsize=(6, 4))
    ax.plot(list(PAPER_MOGAN_E1), list(PAPER_MOGAN_E1.values()), "k--", label="paper MOGAN")
    for n, t in rows.items():
        ks = [k for k in sorted(t, key=int) if t[k]["e1_dm"] is not None]
        ax.plot([int(k) for k in ks], [t[k]["e1_dm"] for k in ks], marker="o", label=f"{int(n):,} points")
    ax.set_xlabel("tower size")
    ax.set_ylabel("E1 error (dm)")
    ax.set_title("MOGAN E1 on the fixed test set by training-set size")
    ax.legend(fontsize=7)
    _save(fig, path)


def plot_training(path: str | Path, curve: list[dict], sizes: tuple[str, ...] = ("1", "2", "4", "6", "8")) -> None:
    """Train and validation E1 per size against epochs (a card's ``train.curve``)."""
    fig, axes = _pyplot().subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, split in zip(axes, ("train", "val")):
        for k in sizes:
            pts = [(c["epoch"], c[split][k]) for c in curve if k in c[split]]
            if pts:
                ax.plot(*zip(*pts), label=f"size {k}")
        ax.set_xlabel("epoch")
        ax.set_ylabel("E1 error (dm)")
        ax.set_yscale("log")
        ax.set_title(f"{split} E1 by tower size")
        ax.legend(fontsize=7)
    _save(fig, path)
