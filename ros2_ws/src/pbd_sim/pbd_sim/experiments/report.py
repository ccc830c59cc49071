"""
Markdown tables and matplotlib figures for the results of :mod:`.paper`.

Each ``write_<experiment>(result, out_dir, command)`` writes ``<experiment>.json``,
``<experiment>.md`` and ``<experiment>.png`` and returns their paths. matplotlib is
imported here only (with the headless Agg backend).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["write_result"]


def _pct(r: dict[str, Any]) -> str:
    lo, hi = r["ci95"]
    return f"{100 * r['rate']:.0f}% ({r['k']}/{r['n']}; 95% CI {100 * lo:.0f}-{100 * hi:.0f}%)"


def _iqr(s: dict[str, float]) -> str:
    if not s["n"]:
        return "-"
    return f"{s['median']:g} [{s['p25']:g}-{s['p75']:g}] (n={s['n']})"


def _ties(t: dict[str, float]) -> str:
    return f"{100 * t['share']:.0f}% of {t['additions']}" if t["additions"] else "-"


def _short(features) -> str:
    return ", ".join(f.replace("object.", "o.").replace("place.", "p.") for f in features)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _header(result: dict, command: str, title: str) -> list[str]:
    c = result["config"]
    return [f"# {title}", "", "Command:", "", f"    {command}", "",
            f"Seeds: {c['seeds']} (seed base {c['seed_base']}); strategies: "
            f"{', '.join(c['strategies'])}.", ""]


# --------------------------------------------------------------------------- Fig. 4

def _fig4_md(result: dict, command: str) -> str:
    c = result["config"]
    lines = _header(result, command, "Fig. 4 -- accuracy against subset size (8 features)")
    lines += [f"ID3 trained on {c['fig4_train_demos']} random demonstrations of task1 and "
              f"tested on {c['fig4_test_demos']} fresh ones, for all 255 subsets of: "
              f"{_short(result['features'])}. True features: "
              f"{_short(result['true_features'])}.", "",
              "Means are over subsets of the size and seeds; the 10-90% range is over "
              "seeds of the per-seed mean.", "",
              "| size | subsets | train mean [p10-p90] | test mean [p10-p90] "
              "| best test (mean over seeds) | subsets with train 100% | with test 100% |",
              "|---|---|---|---|---|---|---|"]
    for b in result["by_size"]:
        lines.append(
            f"| {b['size']} | {b['subsets']} | {b['train_mean']:.3f} "
            f"[{b['train_seed_p10']:.3f}-{b['train_seed_p90']:.3f}] | {b['test_mean']:.3f} "
            f"[{b['test_seed_p10']:.3f}-{b['test_seed_p90']:.3f}] | {b['test_best_mean']:.3f} | "
            f"{100 * b['share_train_100']:.1f}% | {100 * b['share_test_100']:.1f}% |")
    t = result["true_subset"]
    lines += ["", f"The true subset: train {t['train_mean']:.3f}, test {t['test_mean']:.3f}, "
              f"test 100% in {100 * t['rate_test_100']:.0f}% of seeds.", ""]
    return "\n".join(lines)


def _fig4_png(result: dict, path: Path) -> None:
    plt = _plt()
    b = result["by_size"]
    k = [x["size"] for x in b]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for key, label, color in (("train", "training accuracy", "tab:blue"),
                              ("test", "testing accuracy", "tab:orange")):
        ax.plot(k, [x[f"{key}_mean"] for x in b], "o-", color=color, label=f"{label} (mean)")
        ax.fill_between(k, [x[f"{key}_seed_p10"] for x in b], [x[f"{key}_seed_p90"] for x in b],
                        color=color, alpha=0.2)
    ax.plot(k, [x["test_best_mean"] for x in b], "s--", color="tab:green",
            label="best testing accuracy of the size")
    ax.plot(k, [x["share_train_100"] for x in b], "^:", color="tab:gray",
            label="share of subsets with 100% training")
    ax.axvline(len(result["true_features"]), color="k", lw=0.5)
    ax.set_xlabel("number of features in the subset")
    ax.set_ylabel("accuracy / share")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"Fig. 4: all subsets of 8 features, {result['config']['seeds']} seeds")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --------------------------------------------------------------------------- Fig. 5

def _fig5_md(result: dict, command: str) -> str:
    c = result["config"]
    lines = _header(result, command, "Fig. 5 -- testing accuracy per demonstration, 5 tasks")
    lines += [f"Random instructor, {c['fig5_demos']} demonstrations per task. Testing accuracy "
              "of demonstration n = the model learnt from demonstrations 1..n-1 on "
              "demonstration n. Column order 'fixed' is the domain's (object.background_color "
              "first); 'shuffled' permutes the 30 columns per seed, so CMIM's "
              "first-column tie-breaking favours no feature.", "",
              "Mean testing accuracy per demonstration:", "",
              "| strategy | columns | task | " +
              " | ".join(str(d) for d in result["runs"][0]["demonstrations"]) + " |",
              "|---|---|---|" + "---|" * len(result["runs"][0]["demonstrations"])]
    for r in result["runs"]:
        lines.append(f"| {r['strategy']} | {r['column_order']} | {r['task']} | " +
                     " | ".join(f"{v:.2f}" for v in r["test_mean"]) + " |")
    lines += ["", f"After demonstration {c['fig5_demos']}:", "",
              "| strategy | columns | task | true features | test 100% | subset = true set "
              "| true set within subset | subset size mean (sd) "
              "| SFS additions decided by a tie |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in result["runs"]:
        f = r["final"]
        lines.append(f"| {r['strategy']} | {r['column_order']} | {r['task']} | "
                     f"{_short(r['true_features'])} | {_pct(f['rate_test_100'])} | "
                     f"{_pct(f['rate_subset_is_true'])} | {_pct(f['rate_true_within_subset'])} | "
                     f"{f['subset_size_mean']:.1f} ({f['subset_size_sd']:.1f}) | "
                     f"{_ties(r['tied_additions'])} |")
    lines.append("")
    return "\n".join(lines)


def _fig5_png(result: dict, path: Path) -> None:
    plt = _plt()
    groups = sorted({(r["strategy"], r["column_order"]) for r in result["runs"]})
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.0), squeeze=False,
                             sharey=True)
    for ax, (strategy, order) in zip(axes[0], groups):
        for r in result["runs"]:
            if (r["strategy"], r["column_order"]) != (strategy, order):
                continue
            d = r["demonstrations"]
            line, = ax.plot(d, r["test_mean"], "o-", ms=3, label=r["task"])
            ax.fill_between(d, r["test_p25"], r["test_p75"], color=line.get_color(), alpha=0.12)
        ax.set_title(f"{strategy}, {order} columns")
        ax.set_xlabel("demonstration")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("testing accuracy (mean, IQR band)")
    axes[0][-1].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Fig. 5: random instructor, {result['config']['seeds']} seeds per task")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --------------------------------------------------------------------------- Table II

def _table2_md(result: dict, command: str) -> str:
    c = result["config"]
    lines = _header(result, command, "Table II -- random against deliberate instructor (task1)")
    lines += [f"True features: {_short(result['true_features'])}. A run stops when the "
              "promising subset equals the true features and the loop has converged "
              f"(testing and training accuracy 100%), or after {c['table2_max_demos']} "
              f"(random) / {c['table2_max_deliberate']} (deliberate) demonstrations. "
              "Demonstrations needed: median [quartiles] over the runs that found the true "
              "set.", "",
              "| strategy | columns | instructor | true set found | demonstrations needed "
              "| first convergence at | true set at first convergence | final subset size "
              "| SFS additions decided by a tie |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['strategy']} | {r['column_order']} | {r['instructor']} | "
                     f"{_pct(r['rate_true_set_found'])} | {_iqr(r['demonstrations_needed'])} | "
                     f"{_iqr(r['first_convergence'])} | "
                     f"{_pct(r['rate_true_set_at_first_convergence'])} | "
                     f"{_iqr(r['final_subset_size'])} | {_ties(r['tied_additions'])} |")
    lines += ["", "Most common promising sets at the end of the runs:", "",
              "| strategy | columns | instructor | runs | promising set |",
              "|---|---|---|---|---|"]
    for r in result["rows"]:
        for s in r["most_common_final_sets"]:
            lines.append(f"| {r['strategy']} | {r['column_order']} | {r['instructor']} | "
                         f"{s['runs']} | {_short(s['subset'])} |")
    lines.append("")
    return "\n".join(lines)


def _table2_png(result: dict, path: Path) -> None:
    plt = _plt()
    rows = result["rows"]
    labels = [f"{r['strategy']}\n{r['column_order']}\n{r['instructor']}" for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.0))
    rates = [r["rate_true_set_found"] for r in rows]
    x = range(len(rows))
    a1.bar(x, [q["rate"] for q in rates], color="tab:blue", alpha=0.7,
           yerr=[[max(0.0, q["rate"] - q["ci95"][0]) for q in rates],
                 [max(0.0, q["ci95"][1] - q["rate"]) for q in rates]],
           capsize=4)
    a1.set_xticks(list(x), labels, fontsize=7)
    a1.set_ylim(0, 1.02)
    a1.set_ylabel("share of runs that found the true set (95% CI)")
    needed = [r["demonstrations_needed"] for r in rows]
    a2.bar(x, [s["median"] if s["n"] else 0 for s in needed], color="tab:green", alpha=0.7,
           yerr=[[s["median"] - s["p25"] if s["n"] else 0 for s in needed],
                 [s["p75"] - s["median"] if s["n"] else 0 for s in needed]], capsize=4)
    a2.set_xticks(list(x), labels, fontsize=7)
    a2.set_ylabel("demonstrations needed (median, quartiles)")
    c = result["config"]
    fig.suptitle(f"Table II: task1, {c['seeds']} seeds, at most {c['table2_max_demos']} "
                 f"(random) / {c['table2_max_deliberate']} (deliberate) demonstrations")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


_WRITERS = {"fig4": (_fig4_md, _fig4_png), "fig5": (_fig5_md, _fig5_png),
            "table2": (_table2_md, _table2_png)}


def write_result(result: dict, out_dir: Path, command: str) -> list[Path]:
    """Write ``<name>.json``, ``<name>.md`` and ``<name>.png`` for one experiment's result."""
    name = result["experiment"]
    md, png = _WRITERS[name]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.json", out_dir / f"{name}.md", out_dir / f"{name}.png"]
    paths[0].write_text(json.dumps(dict(result, command=command), indent=1) + "\n")
    paths[1].write_text(md(result, command))
    png(result, paths[2])
    return paths
