"""PNG plots: every variable's sets, and control surfaces over a pair of inputs (matplotlib, Agg)."""
from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from fuzzy.engine import RuleBase
from fuzzy.io import replace_atomically
from fuzzy.membership import evaluate


def _plt():
    import matplotlib  # noqa: PLC0415 (heavy; only when plotting)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def _save(fig, path: Path) -> Path:
    return replace_atomically(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png"))


def plot_sets(rb: RuleBase, out_dir: str | os.PathLike) -> list[Path]:
    """One PNG per variable with all its sets; plus `sets.png` with every variable in a grid."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    variables = rb.spec.inputs + rb.spec.outputs
    written = []

    def draw(ax, v):
        x = np.linspace(v.universe[0], v.universe[1], 501)
        for s in v.sets:
            ax.plot(x, evaluate(s.mf, s.params, x), label=s.name.replace("_", " "))
        role = "input" if v in rb.spec.inputs else "output"
        ax.set_title(f"{v.name} ({role})")
        ax.set_xlabel(f"{v.name} [{v.unit}]" if v.unit else v.name)
        ax.set_ylabel("membership")
        ax.set_ylim(-0.02, 1.05)
        ax.legend(fontsize=7, loc="best")

    for v in variables:
        fig, ax = plt.subplots(figsize=(6, 3.2))
        draw(ax, v)
        written.append(_save(fig, out / f"sets_{v.name}.png"))
        plt.close(fig)
    cols = 3 if len(variables) > 4 else 2
    rows = -(-len(variables) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.2 * rows), squeeze=False)
    for ax, v in zip(axes.flat, variables):
        draw(ax, v)
    for ax in list(axes.flat)[len(variables):]:
        ax.axis("off")
    fig.suptitle(f"rule base {rb.name!r}: fuzzy sets")
    fig.tight_layout()
    written.append(_save(fig, out / "sets.png"))
    plt.close(fig)
    return written


def surface(rb: RuleBase, x: str, y: str, output: str, fixed: Mapping[str, float] | None = None,
            points: int = 41) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The output over an x-y grid, other inputs at `fixed` (default: their universe midpoints)."""
    for name in (x, y):
        if name not in rb.ranges:
            raise ValueError(f"unknown input {name!r}; inputs are {', '.join(rb.input_names)}")
    if output not in rb.output_names:
        raise ValueError(f"unknown output {output!r}; outputs are {', '.join(rb.output_names)}")
    fixed = dict(fixed or {})
    X, Y = np.meshgrid(np.linspace(*rb.ranges[x], points), np.linspace(*rb.ranges[y], points))
    inputs = {}
    for name in rb.input_names:
        if name == x:
            inputs[name] = X.ravel()
        elif name == y:
            inputs[name] = Y.ravel()
        else:
            lo, hi = rb.ranges[name]
            inputs[name] = np.full(X.size, float(fixed.get(name, 0.5 * (lo + hi))))
    Z = rb.infer_batch(inputs)[output].reshape(X.shape)
    return X, Y, Z


def plot_surface(rb: RuleBase, x: str, y: str, output: str, out_dir: str | os.PathLike,
                 fixed: Mapping[str, float] | None = None) -> Path:
    plt = _plt()
    X, Y, Z = surface(rb, x, y, output, fixed)
    unit = {v.name: v.unit for v in rb.spec.inputs + rb.spec.outputs}
    rest = {n: fixed.get(n) if fixed and n in fixed else 0.5 * sum(rb.ranges[n])
            for n in rb.input_names if n not in (x, y)}
    fig = plt.figure(figsize=(12, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True)
    ax.view_init(elev=30, azim=-125)
    ax.set_xlabel(f"{x} [{unit[x]}]")
    ax.set_ylabel(f"{y} [{unit[y]}]")
    ax.set_zlabel(f"{output} [{unit[output]}]")
    ax2 = fig.add_subplot(1, 2, 2)
    filled = ax2.contourf(X, Y, Z, levels=20, cmap="viridis")
    ax2.contour(X, Y, Z, levels=10, colors="k", linewidths=0.4)
    fig.colorbar(filled, ax=ax2, label=f"{output} [{unit[output]}]")
    ax2.set_xlabel(f"{x} [{unit[x]}]")
    ax2.set_ylabel(f"{y} [{unit[y]}]")
    fig.suptitle(f"{output} over {x} x {y}" + ("".join(f", {k}={v:g}" for k, v in rest.items())))
    path = Path(out_dir) / f"surface_{output}_{x}_{y}.png"
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    _save(fig, path)
    plt.close(fig)
    return path


def plot_inference(rb: RuleBase, inputs: Mapping[str, float], path: str | os.PathLike, *, clamp: bool = False) -> Path:
    """One inference explained: each output's sets, its aggregated set (shaded) and the centroid."""
    plt = _plt()
    res = rb.infer(inputs, clamp=clamp, explain=True)
    outs = rb.spec.outputs
    fig, axes = plt.subplots(1, len(outs), figsize=(5.5 * len(outs), 3.4), squeeze=False)
    for ax, v in zip(axes[0], outs):
        agg = res.aggregated[v.name]  # type: ignore[index]
        x = np.array(agg["universe"])
        for s in v.sets:
            ax.plot(x, evaluate(s.mf, s.params, x), lw=0.8, alpha=0.6, label=s.name.replace("_", " "))
        ax.fill_between(x, agg["membership"], color="tab:gray", alpha=0.5, label="aggregated")
        y = res.outputs[v.name]
        ax.axvline(y, color="k", lw=1.5)
        ax.set_title(f"{v.name} = {y:.4g} {v.unit}")
        ax.set_xlabel(f"{v.name} [{v.unit}]")
        ax.set_ylim(0, 1.05)
        ax.legend(fontsize=7)
    fig.suptitle(", ".join(f"{k}={val:g}" for k, val in res.inputs.items())
                 + (f"  (clamped: {', '.join(res.clamped)})" if res.clamped else ""))
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _save(fig, path)
    plt.close(fig)
    return path
