"""Write a benchmark's `summary.json` and the human `report.html` (paper-style table and plots)."""

from __future__ import annotations

import base64
import io
import json
from collections import Counter
from pathlib import Path
from typing import Any

from jinja2 import Environment, PackageLoader, select_autoescape

from protoact.action_space import load_action_space
from protoact.bench.scoring import BenchReport

METRIC_LABELS = {
    "action_f1": "Action F1 ↑",
    "monitor_f1": "Monitor F1 ↑",
    "action_param_f1": "Action param F1 ↑",
    "monitor_param_f1": "Monitor param F1 ↑",
    "action_bleu": "Action BLEU ↑",
    "monitor_bleu": "Monitor BLEU ↑",
    "action_scibert": "Action SciBERTScore ↑",
    "monitor_scibert": "Monitor SciBERTScore ↑",
    "ldn": "L_dn ↓",
}


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _per_protocol_bars(report: BenchReport, metrics: list[str]) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    slugs = list(report.per_protocol)
    fig, axes = plt.subplots(len(metrics), 1, figsize=(max(8, 0.6 * len(slugs)), 2.2 * len(metrics)), sharex=True)
    axes = [axes] if len(metrics) == 1 else list(axes)
    for ax, metric in zip(axes, metrics, strict=True):
        values = [report.per_protocol[s].summary.get(metric) or 0.0 for s in slugs]
        ax.bar(range(len(slugs)), values, color="#c0392b" if metric == "ldn" else "#2e86c1")
        ax.set_ylabel(METRIC_LABELS.get(metric, metric), fontsize=8)
        ax.set_ylim(0, max(1.0, max(values, default=0) * 1.1))
        ax.grid(axis="y", alpha=0.3)
    axes[-1].set_xticks(range(len(slugs)))
    axes[-1].set_xticklabels(slugs, rotation=60, ha="right", fontsize=8)
    return _png(fig)


def primitive_frequencies(programs: dict[str, dict[str, Any] | None]) -> tuple[list[str], list[str], list[list[int]]]:
    names = list(load_action_space().actions)
    rows, matrix = [], []
    for slug, program in programs.items():
        counts: Counter[str] = Counter()
        for stage in (program or {}).get("stages", []):
            for item in stage.get("subtasks", []):
                if isinstance(item, dict) and isinstance(item.get("action"), str):
                    counts[item["action"].strip()] += 1
        rows.append(slug)
        matrix.append([counts.get(n, 0) for n in names])
    return rows, names, matrix


def _heatmap(title: str, programs: dict[str, dict[str, Any] | None]) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, names, matrix = primitive_frequencies(programs)
    fig, ax = plt.subplots(figsize=(12, 0.35 * len(rows) + 2.5))
    im = ax.imshow(matrix, aspect="auto", cmap="YlGnBu")
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(rows, fontsize=8)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=70, ha="right", fontsize=7)
    for i, row in enumerate(matrix):
        for j, v in enumerate(row):
            if v:
                ax.text(j, i, str(v), ha="center", va="center", fontsize=6,
                        color="white" if v > max(max(r) for r in matrix) / 2 else "black")
    ax.set_title(title)
    fig.colorbar(im, ax=ax, fraction=0.02)
    return _png(fig)


def write_summary(report: BenchReport, out_dir: Path, extra: dict[str, Any] | None = None) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    data = report.to_dict()
    if extra:
        data.update(extra)
    path = out_dir / "summary.json"
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


def render_html(report: BenchReport, *, title: str = "ProtoAct benchmark", ablation: list[dict[str, Any]] | None = None,
                judge: dict[str, Any] | None = None) -> str:
    metrics = report.metrics
    shown = [m for m in METRIC_LABELS if m in metrics]
    plotted = [m for m in shown if metrics[m]["n"]]
    env = Environment(loader=PackageLoader("protoact.bench", "templates"), autoescape=select_autoescape())
    return env.get_template("report.html.j2").render(
        title=title,
        config=report.config,
        timings=report.timings,
        labels=METRIC_LABELS,
        shown=shown,
        metrics=metrics,
        per_protocol=report.per_protocol,
        missing=report.missing,
        failed=report.failed,
        bars=_per_protocol_bars(report, plotted) if report.per_protocol and plotted else None,
        heat_pred=_heatmap("Predicted action primitives", {s: o.pred_program for s, o in report.per_protocol.items()}),
        heat_gt=_heatmap("Ground-truth action primitives", {s: o.gt_program for s, o in report.per_protocol.items()}),
        ablation=ablation,
        judge=judge,
    )


def write_report(report: BenchReport, out_dir: Path, *, extra: dict[str, Any] | None = None, **html_kwargs: Any) -> tuple[Path, Path]:
    summary = write_summary(report, out_dir, extra)
    html = out_dir / "report.html"
    html.write_text(render_html(report, **html_kwargs), encoding="utf-8")
    return summary, html
