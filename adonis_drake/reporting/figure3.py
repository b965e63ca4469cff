"""The Figure 3 reproduction: the paper's numbers beside ours, the paper's claims checked, plots.

Pure pandas/matplotlib on the per-controller evaluation tables; nothing here simulates.
Units: the paper prints squared jerk in m^2/sec^6, but integral |x'''|^2 dt has units m^2/s^5
(a per-sample sum without dt would be m^2/s^6 and grow with the sampling rate). We report the
integral and compare with the paper by ranks and ratios, not absolute values.
"""

import pathlib
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.evaluation.metrics import HANDOVER_S
from adonis_drake.model import PAPER_FIGURE3_PATH

UNIT_NOTE = ("Units: the paper prints squared jerk in m^2/sec^6; the integral of |x'''|^2 over time has "
             "units m^2/s^5, which is what this project reports. Compare by ranks and ratios, not values.")


def load_paper_figure3(path: pathlib.Path = PAPER_FIGURE3_PATH) -> pd.DataFrame:
    """The paper's Figure 3 (subtask, description, moving_hand, human/torque/force jerk and time)."""
    return pd.read_csv(path)


# Our columns the paper's readings are checked on: our runs of its two controllers (the others are
# extra columns, e.g. a variant of a controller or another controller).
PAPER_CONTROLLER_COLUMNS = ("torque", "force")


@dataclass(frozen=True)
class OurColumn:
    """One of our runs as a pair of Figure 3 columns, ours_<name>_jerk and ours_<name>_time_s."""

    run: str  # the run stem whose evaluation table fills it
    name: str  # the column stem, e.g. "torque" or "force_orientation"
    label: str = ""  # its header in figure3.md (the paper's two: "ours torque", "ours force")
    description: str = ""  # what it is, said under the table (extra columns only)

    @property
    def extra(self) -> bool:
        """Whether it is beside the paper's comparison (not one of PAPER_CONTROLLER_COLUMNS)."""
        return self.name not in PAPER_CONTROLLER_COLUMNS


def figure3_table(paper: pd.DataFrame, ours: dict[str, pd.DataFrame], columns: list[OurColumn]) -> pd.DataFrame:
    """Paper's six columns beside ours: one pair per column spec (NaN where not done); an extra
    column whose run is not in `ours` is left out, one of the paper's controllers' is required."""
    out = paper[["subtask", "moving_hand", "human_jerk", "human_time_s", "torque_jerk", "torque_time_s",
                 "force_jerk", "force_time_s"]].copy()
    for column in columns:
        if column.extra and column.run not in ours:
            continue
        table, name = ours[column.run].set_index("subtask"), column.name
        out[f"ours_{name}_jerk"] = [table.loc[k, "jerk_m2_s5"] if k in table.index else np.nan for k in out.subtask]
        out[f"ours_{name}_time_s"] = [table.loc[k, "duration_s"] if k in table.index else np.nan for k in out.subtask]
    return out


def _fmt(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "*"
    return f"{x:.{digits}g}" if abs(x) < 1e5 else f"{x:.2e}"


def figure3_markdown(table: pd.DataFrame, columns: list[OurColumn]) -> str:
    """figure3.md: the table as Markdown with the unit note; extra columns where they were run."""
    extras = [c for c in columns if c.extra and f"ours_{c.name}_jerk" in table.columns]
    optional = [c.name for c in extras]
    header = ("| subtask | hand | human jerk | human s | paper torque jerk | paper torque s | paper force jerk "
              "| paper force s | ours torque jerk | ours torque s | ours force jerk | ours force s |"
              + "".join(f" {c.label} jerk | {c.label} s |" for c in extras))
    notes = " ".join(f'"{c.label.capitalize()}": {c.description}.' for c in extras)
    if optional:
        notes += " The paper's readings are checked on the hand-tuned, paper-mode columns."
    lines = ["# Figure 3, reproduced", "", UNIT_NOTE, "",
             "Paper columns: squared hand jerk and duration from Matarić, Zordan & Mason (1998), Figure 3. "
             "Ours: ∫|x‴|² dt of the moving palm (m²/s⁵) and the subtask's duration (s). "
             "`*`: not performed (the force field in paper mode cannot turn the palm). " + notes, "",
             header, "|" + "---|" * (12 + 2 * len(optional))]
    for r in table.itertuples():
        lines.append(f"| {r.subtask} | {r.moving_hand} | {_fmt(r.human_jerk)} | {_fmt(r.human_time_s)} | "
                     f"{_fmt(r.torque_jerk)} | {_fmt(r.torque_time_s)} | {_fmt(r.force_jerk)} | "
                     f"{_fmt(r.force_time_s)} | {_fmt(r.ours_torque_jerk)} | {_fmt(r.ours_torque_time_s, 3)} | "
                     f"{_fmt(r.ours_force_jerk)} | {_fmt(r.ours_force_time_s, 3)} |"
                     + "".join(f" {_fmt(getattr(r, f'ours_{n}_jerk'))} | {_fmt(getattr(r, f'ours_{n}_time_s'), 3)} |"
                               for n in optional))
    return "\n".join(lines) + "\n"


def spearman(a: pd.Series, b: pd.Series) -> float:
    """Spearman rank correlation over the rows where both are present (average ranks for ties)."""
    mask = a.notna() & b.notna()
    if mask.sum() < 3:
        return float("nan")
    return float(np.corrcoef(a[mask].rank(), b[mask].rank())[0, 1])


@dataclass
class Claim:
    """One reading of Figure 3 (REFERENCE.md section 1), checked on this run."""

    text: str
    passed: bool
    detail: str


def check_claims(table: pd.DataFrame) -> list[Claim]:
    """The paper's readings of Figure 3, each PASS or FAIL on our columns, with the numbers."""
    both = table[table.ours_force_jerk.notna() & table.ours_torque_jerk.notna()]
    ratio = both.ours_torque_jerk / both.ours_force_jerk
    claims = [
        Claim("Force-field jerk is below torque-driven jerk on every subtask both perform.",
              bool(len(both) == 10 and (ratio > 1).all()),
              f"{len(both)} subtasks; torque/force jerk ratio {ratio.min():.3g}x to {ratio.max():.3g}x "
              f"(paper {(both.torque_jerk / both.force_jerk).min():.3g}x to "
              f"{(both.torque_jerk / both.force_jerk).max():.3g}x)."),
        Claim("Force-field subtasks take longer (paper: 1.6-3.4 s against 0.3-1.0 s).",
              bool((both.ours_force_time_s > both.ours_torque_time_s).all()),
              f"force {both.ours_force_time_s.min():.2f}-{both.ours_force_time_s.max():.2f} s, torque "
              f"{both.ours_torque_time_s.min():.2f}-{both.ours_torque_time_s.max():.2f} s."),
        Claim("Subtasks 3 and 4 (palm rotations) are not applicable to the force field.",
              bool(table.set_index("subtask").loc[[3, 4], "ours_force_jerk"].isna().all()),
              "no force-field jerk or time recorded for 3 and 4."),
    ]
    torque = table.set_index("subtask").ours_torque_jerk
    smallest_two = set(torque.nsmallest(2).index)
    claims.append(Claim("The palm rotations (3, 4) are the smoothest torque-driven subtasks.",
                        smallest_two == {3, 4},
                        f"two smallest torque-driven jerks: subtasks {sorted(smallest_two)} "
                        f"({', '.join(f'{k}: {torque[k]:.3g}' for k in sorted(smallest_two))}); "
                        f"3: {torque[3]:.3g}, 4: {torque[4]:.3g}."))
    jerkiest = []
    for column in ("ours_torque_jerk", "ours_force_jerk"):
        col = table.set_index("subtask")[column].dropna()
        ranks = col.rank(ascending=False)
        jerkiest.append((column, {k: int(ranks[k]) for k in (7, 8)}, len(col)))
    ok = all(all(r <= n / 2 for r in ranks.values()) for _, ranks, n in jerkiest)
    claims.append(Claim("Behind the head (7, 8) is among the jerkiest (top half) in every column.", ok,
                        "; ".join(f"{c}: ranks {r} of {n}" for c, r, n in jerkiest) + "."))
    force = table.set_index("subtask").ours_force_jerk.dropna()
    smooth = force.idxmin()
    claims.append(Claim("Moving to the hips (11, 12) is the smoothest force-field subtask.", smooth in (11, 12),
                        f"smoothest force-field subtask: {smooth} ({force[smooth]:.3g}); "
                        f"11: {force[11]:.3g}, 12: {force[12]:.3g}."))
    return claims


def claims_markdown(table: pd.DataFrame, claims: list[Claim]) -> str:
    """claims.md: each claim PASS/FAIL with its numbers, the rank correlations, the unit note."""
    lines = ["# The paper's claims on this reproduction", "", UNIT_NOTE, ""]
    for c in claims:
        lines.append(f"- **{'PASS' if c.passed else 'FAIL'}** — {c.text} {c.detail}")
    lines += ["", "## Spearman rank correlation of jerk across subtasks", "",
              "| ours | with the paper's matching column | with the human column |", "|---|---|---|"]
    for ours, paper in (("ours_torque_jerk", "torque_jerk"), ("ours_force_jerk", "force_jerk")):
        lines.append(f"| {ours} | {spearman(table[ours], table[paper]):.2f} | "
                     f"{spearman(table[ours], table['human_jerk']):.2f} |")
    lines += ["", "Duration rank correlations: "
              f"ours torque vs paper torque {spearman(table.ours_torque_time_s, table.torque_time_s):.2f}, "
              f"ours force vs paper force {spearman(table.ours_force_time_s, table.force_time_s):.2f}."]
    return "\n".join(lines) + "\n"


def fair_comparison_markdown(ours: dict[str, pd.DataFrame], columns: list[OurColumn]) -> str:
    """claims.md's fair comparison: raw squared jerk falls as T^-5, so a slower controller looks
    smoother; each run's jerk divided by the minimum-jerk bound of the same move and duration and
    by its via-point bound, with and without the hand-over bursts (`HANDOVER_S` at each end of a
    window), beside its time, peak palm speed, clearance and goals, over the subtasks every
    standard run performs (medians; a run's total time and its extremes)."""
    runs = [c for c in columns if c.run in ours]
    frames = {c.run: ours[c.run].set_index("subtask") for c in runs}
    shared = sorted(set.intersection(*(set(f.index[f["jerk_m2_s5"].notna()]) for f in frames.values())))
    lines = ["", "## A fair comparison", "",
             "Squared jerk falls as the inverse fifth power of a movement's time, so the raw readings above favour "
             "the slower controller. Here each run's jerk is divided by the least a move of the same start, end and "
             f"time can have (the straight minimum-jerk bound) and by the least through the plan's via points, on "
             f"the {len(shared)} subtasks every run performs ({', '.join(map(str, shared))}); 'inner' leaves out "
             f"the first and last {HANDOVER_S * 1000:g} ms of each window, where a controller hands one subtask over "
             "to the next (its ratio divides by the whole window's bound, so it may fall below 1). Medians over the "
             "subtasks; time is their total.", "",
             "| run | jerk / min-jerk bound | jerk / via-point bound | inner jerk / via-point bound | time s "
             "| peak palm speed m/s | min clearance cm | reached |", "|---|---|---|---|---|---|---|---|"]
    for c in runs:
        f = frames[c.run].loc[shared]
        lines.append(f"| {c.label} | {_fmt(float((f.jerk_m2_s5 / f.min_jerk_bound_m2_s5).median()))} | "
                     f"{_fmt(float(f.jerk_over_via_bound.median()))} | "
                     f"{_fmt(float((f.jerk_inner_m2_s5 / f.via_bound_m2_s5).median()))} | "
                     f"{_fmt(float(f.duration_s.sum()))} | {_fmt(float(f.peak_speed_m_s.max()))} | "
                     f"{_fmt(100 * float(f.min_clearance_m.min()), 2)} | {int(f.reached.sum())}/{len(f)} |")
    defaults = [c for c in runs if "_" not in c.name]  # each controller's own run (a variant's is name_variant)
    lines += ["", "Per subtask, jerk over the via-point bound (and without the hand-overs):", "",
              "| subtask | " + " | ".join(c.label for c in defaults) + " |", "|---|" + "---|" * len(defaults)]
    for k in shared:
        cells = [f"{_fmt(float(frames[c.run].loc[k, 'jerk_over_via_bound']))} "
                 f"({_fmt(float(frames[c.run].loc[k, 'jerk_inner_m2_s5'] / frames[c.run].loc[k, 'via_bound_m2_s5']))})"
                 for c in defaults]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def jerk_ranks(column: pd.Series, subtasks=(7, 8)) -> tuple[dict[int, int], int]:
    """({subtask: its rank by jerk, 1 the jerkiest}, how many subtasks the column has) of the
    `subtasks` in one Figure 3 jerk column (indexed by subtask; not performed: NaN, left out)."""
    present = column.dropna()
    ranks = present.rank(ascending=False, method="min")
    return {k: int(ranks[k]) for k in subtasks if k in ranks.index}, len(present)


def touch_claims(table: pd.DataFrame, head_touched: list[int]) -> list[Claim]:
    """The paper's explanation of 7-8 tested: for each paper controller run with touches, whether
    each subtask that touches the head is among the jerkiest (top half) with contact, as the
    human's 7 and 8 are, beside its rank without contact."""
    human, n_human = jerk_ranks(table.set_index("subtask").human_jerk, head_touched)
    claims = []
    for name in PAPER_CONTROLLER_COLUMNS:
        touch_column = f"ours_{name}_touch_jerk"
        if touch_column not in table.columns:
            continue
        with_contact, n = jerk_ranks(table.set_index("subtask")[touch_column], head_touched)
        without, _ = jerk_ranks(table.set_index("subtask")[f"ours_{name}_jerk"], head_touched)
        for k, rank in with_contact.items():
            # "With contact ... is": the verdict is on the rank with contact; the rank without it
            # (which may be as high) is beside it, for the reader to see what the touch changed.
            claims.append(Claim(f"With the head touched, subtask {k} is among the jerkiest (top half) under the "
                                f"{name} controller, as in the human column.", rank <= n / 2,
                                f"rank {rank} of {n} with contact, {without[k]} without; the human's {human[k]} "
                                f"of {n_human}."))
    return claims


def touch_markdown(table: pd.DataFrame, claims: list[Claim], head_touched: list[int]) -> str:
    """claims.md's section on the paper's explanation of 7-8 (it ran only where runs with touches did)."""
    columns = [("human", "human_jerk")] + [(label, f"ours_{name}{suffix}_jerk") for name in PAPER_CONTROLLER_COLUMNS
                                           for suffix, label in (("", f"ours {name}, no contact"),
                                                                 ("_touch", f"ours {name}, touching"))
                                           if f"ours_{name}{suffix}_jerk" in table.columns]
    touched = ", ".join(map(str, head_touched)) or "none"
    lines = ["", "## Touch: the paper's explanation of 7-8", "",
             "The paper explains why its simulated jerk differs from the human's in 7-8: the human's hand made "
             "contact with the head, the simulated arm ended \"behind, but not in contact with, the head\". Here "
             f"the same controllers dance the Macarena with touches; the subtasks that touch the head: {touched}. "
             "Rank 1 is the jerkiest subtask of a column.", "",
             "| column | 7: rank | 8: rank | subtasks | 7: jerk | 8: jerk |", "|---|---|---|---|---|---|"]
    for label, column in columns:
        series = table.set_index("subtask")[column]
        ranks, n = jerk_ranks(series)
        lines.append(f"| {label} | {ranks.get(7, '*')} | {ranks.get(8, '*')} | {n} | {_fmt(series.get(7))} | "
                     f"{_fmt(series.get(8))} |")
    lines.append("")
    lines += [f"- **{'PASS' if c.passed else 'FAIL'}** — {c.text} {c.detail}" for c in claims]
    return "\n".join(lines) + "\n"


def figure3_report(ours: dict[str, pd.DataFrame], columns: list[OurColumn], *,
                   head_touched: list[int] | None = None) -> tuple[pd.DataFrame, list[Claim], dict[str, str]]:
    """The table, the claims, and the report files' texts (figure3.md, claims.md) by file name;
    `ours` maps run stems to their evaluation tables, `columns` says which run fills which column
    (the two of PAPER_CONTROLLER_COLUMNS are required). Where runs with touches are among the
    columns, the claims gain the test of the paper's explanation of 7-8 on the subtasks whose
    dance touches the head (`head_touched`)."""
    table = figure3_table(load_paper_figure3(), ours, columns)
    claims = check_claims(table)
    claims_text = claims_markdown(table, claims) + fair_comparison_markdown(ours, columns)
    if any(c.name.endswith("_touch") for c in columns):
        touching = touch_claims(table, head_touched or [])
        claims_text += touch_markdown(table, touching, head_touched or [])
        claims += touching
    return table, claims, {"figure3.md": figure3_markdown(table, columns), "claims.md": claims_text}
