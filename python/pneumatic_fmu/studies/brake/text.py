"""The prose of docs/brake.md (:mod:`pneumatic_fmu.studies.brake.report` assembles the document): the
result, the brake model, the mechanism and what the rig must have had, with every number
taken from the records."""

from __future__ import annotations

import math

from . import study as B


SHORT = {"brake.staticRatio": "static", "brake.dwellTime": "tau_d", "brake.stribeckVelocity": "v_S",
         "brake.viscousVelocity": "v_V", "brake.strengtheningVelocity": "v_L",
         "brake.preslidingLength": "z_C", "brake.dampingTime": "tau_b"}
UNIT_SCALE = {"brake.dwellTime": (1e3, "ms"), "brake.stribeckVelocity": (1e3, "mm/s"),
              "brake.viscousVelocity": (1e3, "mm/s"), "brake.strengtheningVelocity": (1e3, "mm/s"),
              "brake.preslidingLength": (1e3, "mm"), "brake.dampingTime": (1e3, "ms")}


def values_text(rec: dict, params=None) -> str:
    names = [p.name for p in params] if params else [k for k in B.OFF if rec[k] != B.OFF[k]]
    parts = []
    for k in names:
        scale, unit = UNIT_SCALE.get(k, (1.0, ""))
        parts.append(f"{SHORT[k]} {rec[k] * scale:.3g}{(' ' + unit) if unit else ''}")
    return ", ".join(parts) or "all off"


def _n(records, pred) -> int:
    return sum(1 for r in records if not r.get("error") and r["phase"] == "sobol" and pred(r))


def _ok(r, sid) -> bool:
    return next(o.ok for o in r["outcomes"] if o.id == sid)


def _exp24(r) -> bool:
    return all(o.ok for o in r["outcomes"] if o.id.startswith("EXP24 "))


def _grounded(r) -> bool:
    return r["sliding_ratio"] <= B.GROUNDING_RATIO


def result(records, today, scn, sobol, ids) -> list[str]:
    n = len(ids)
    best = B.best(records)
    best_g = B.best(records, grounded_only=True)
    all24 = _n(records, _exp24)
    all24_g = _n(records, lambda r: _exp24(r) and _grounded(r))
    settled = _n(records, lambda r: _ok(r, "EXP24 classification"))
    rest = _n(records, lambda r: _ok(r, "EXP24 at_rest_at_end"))
    both = _n(records, lambda r: _ok(r, "EXP24 classification") and _ok(r, "EXP24 at_rest_at_end"))
    settled_g = _n(records, lambda r: _ok(r, "EXP24 classification") and _grounded(r))
    out = ["## Result", "",
           f"* {len(sobol)} sets of {len(B.CANDIDATES)} candidate structures, each judged on {n} statements: the "
           "asserted expectations of EXP22, EXP23, EXP24 and EXP24T (section 5.7, by the reproduction's own checks) "
           "and one on the brake itself (its sliding force 'about' its nominal force, at most 1.5 x brake.F_C at "
           "0.1 m/s: section 5.7 chose 300 N as the *dynamic* friction of a typical actuator).",
           f"* Today's brake (rigid, static 1.2 x sliding) misses {today['misses']} of {n}: EXP24 cycles at "
           f"{today['EXP24.window_pp_mm']:.1f} mm peak to peak.",
           f"* Best set: candidate {best['candidate']} ({values_text(best)}), {best['misses']} missed, EXP24 "
           f"p-p {best['EXP24.window_pp_mm']:.2f} mm; best grounded set: candidate {best_g['candidate']} "
           f"({values_text(best_g)}), {best_g['misses']} missed, EXP24 p-p {best_g['EXP24.window_pp_mm']:.2f} mm.",
           f"* **{all24} of {len(sobol)} sets meet every EXP24 statement ({all24_g} of them grounded).** "
           f"{settled} sets end EXP24 without a sustained cycle (p-p below 1 mm over the last 1 s; {settled_g} "
           f"grounded), {rest} with the piston at rest over the last 0.3 s, {both} both.",
           *refinement_line(records),
           f"* The scenarios' brake for EXP22-EXP24 and EXP24T: {values_text(scn)}; it misses {scn['misses']} of "
           f"{n} (" + "; ".join(o.id for o in scn["outcomes"] if not o.ok) + ").",
           ""]
    return out


def refinement_line(records) -> list[str]:
    """The Nelder-Mead phase in one line (none if the records have no refinement)."""
    refined = [r for r in records if not r.get("error") and r["phase"] == "refine"]
    if not refined:
        return []
    starts = ", ".join(sorted({r["candidate"] for r in refined}))
    return [f"* Nelder-Mead from the best grounded sets (candidate {starts}): {len(refined)} evaluations, fewest "
            f"misses {min(r['misses'] for r in refined)}, smallest EXP24 p-p "
            f"{min(r['EXP24.window_pp_mm'] for r in refined):.2f} mm; {sum(_exp24(r) for r in refined)} meet every "
            "EXP24 statement."]


def model_section() -> list[str]:
    return [
        "## The brake model", "",
        "Figure 5.1: two rubber blocks clamped on the piston rod by a scissor, the clamp force set with a screw "
        "and only roughly calibrated (section 5.3). The plant's brake (`plant-fmu/src/model/brake.rs`) is one "
        "material for every clamp force: its sliding force `brake.F_C` (the clamp force times the rubber's "
        "sliding coefficient, the 50, 100 and 300 N of EXP22-EXP24) scales every force it exerts, and its "
        "material constants are shared by the cases, so EXP22, EXP23, EXP24 and EXP24T differ in `brake.F_C` "
        "alone (`tests/test_scenarios_and_metrics.py` checks it). With `brake.F_C` = 0 (the default) no part "
        "of it acts and every other case is bitwise what it was. The parts, each switched off by its default:", "",
        "* **Stiction** (`brake.staticRatio`): the rod breaks away from the blocks at a static force above "
        "the sliding one, Karnopp's (1985) stick state: while it holds, the static friction balances whatever "
        "drives the piston.",
        "* **Dwell-time stiction** (`brake.dwellTime`): the static force grows with the time the blocks have "
        "held the rod, from the force they carried when it stopped toward the full static force, "
        "F_ba = F_held + (F_s - F_held)(1 - exp(-t_rest / tau_d)). Rabinowicz (1951) and Kato et al. (1972) "
        "measured such growth (as a power of time or a saturating exponential); Armstrong-Helouvry's "
        "seven-parameter model (1991) puts it beside the Stribeck curve, as here.",
        "* **Stribeck weakening** (`brake.stribeckVelocity`): while slipping, the force falls from the "
        "break-away force to F_C as exp(-(v / v_S)^2), the Gaussian Stribeck curve of the survey by "
        "Armstrong-Helouvry, Dupont and Canudas de Wit (1994).",
        "* **Velocity strengthening** (`brake.viscousVelocity`, `brake.strengtheningVelocity`): a part that "
        "grows with the sliding speed, linear (F_C v / v_V), or linear below v_L and with the logarithm of "
        "the speed above it, F_C (v_L / v_V) ln(1 + v / v_L). Rubber sliding on a hard surface rubs harder the "
        "faster it slides, over decades of speed, up to a maximum set by its viscoelastic losses (Grosch 1963, "
        "Schallamach 1963); the logarithmic form is also the direct effect a ln v of the rate-and-state laws "
        "(Dieterich 1979, Ruina 1983).",
        "* **Pre-sliding compliance** (`brake.preslidingLength`, `brake.dampingTime`): before the rod slides "
        "through them the blocks shear, a spring k = F_C / z_C and a damper k tau_b between the rod and the "
        "point where they last stuck. Dahl (1968) described this elastic range before gross sliding; the LuGre "
        "model (Canudas de Wit, Olsson, Astrom and Lischinsky 1995) writes it as the deflection of bristles. "
        "Here the deflection is x - x_anchor and the blocks slip once it carries the break-away force: the "
        "elasto-plastic limit of those models (Dupont et al. 2002, with the elastic range reaching to "
        "break-away), which needs no new continuous state. The integrator locates both transitions as state "
        "events, as it does Karnopp's stick and break-away: slip when |k (x - x_anchor)| reaches F_ba, hold "
        "again (the anchor placed so the force stays continuous) when the rod stops.", "",
    ]


def mechanism(records, today, scn) -> list[str]:
    """The mechanism in a few sentences, with numbers from the records."""
    def best_of(cid):
        return B.best(records, cid)

    def smallest_cycle(cid):
        return min((r for r in records if not r.get("error") and r["candidate"] == cid),
                   key=lambda r: r["EXP24.window_pp_mm"])

    d, e, f = best_of("D"), best_of("E"), smallest_cycle("F")
    return [
        "## The mechanism", "",
        "With the gains of EXP24 (tau_c 1 ms, K_p 3e-9 m^3/N) the relay of scheme 3 is all but a position "
        "relay: K_p times the pressure difference the brake can hold (about (1.2 x 300 + 22) N / (A - C_FP)) "
        "is 0.44 mm, so the piston stays at rest only if it stops within about half a millimetre of the "
        "target; there the relay holds the pressure difference below break-away, the drive 'insensitive' "
        "of section 5.7. Anywhere else the valves drive it until it breaks away, and it crosses the target "
        "with the chambers still filling toward the old direction. Each stop therefore lands as far past the "
        "target as the slip's energy carries it, and the sequence of stops converges only if that overshoot "
        "is smaller than the error the slip started from.",
        f"* Rigid Coulomb friction with stiction (A, today's brake): the overshoot grows with the error, and "
        f"they meet at {today['EXP24.window_pp_mm'] / 2:.0f} mm either side: the "
        f"{today['EXP24.window_pp_mm']:.0f} mm cycle, stuck at both ends. Dwell-time stiction (B) and a "
        "Stribeck curve (C) change the break-away force and so the start of each slip, not its energy; "
        "neither stops the cycle.",
        f"* Velocity strengthening takes energy out of every slip: the linear part (D) damps the stops into "
        f"the hold zone ({values_text(d, B.candidate('D').params)}: EXP24 p-p {d['EXP24.window_pp_mm']:.2f} mm, "
        f"settled at {d['EXP24.settle_time_s'] if d['EXP24.settle_time_s'] is None else round(d['EXP24.settle_time_s'], 2)} s), "
        f"but only with a brake that rubs {d['sliding_ratio']:.1f} times its nominal force at 0.1 m/s, and it slows "
        "the approach so much that the last stop comes late in the record. The logarithmic form (E), strong "
        f"where the slips near the target are slow and weak at the approach speed, does the same with "
        f"{e['sliding_ratio']:.1f} x F_C ({values_text(e, B.candidate('E').params)}: EXP24 p-p "
        f"{e['EXP24.window_pp_mm']:.2f} mm).",
        f"* Pre-sliding compliance (F) widens the zone the piston is caught in by the blocks' reach (z_C times "
        f"the static ratio) and shortens the slips: its smallest EXP24 cycle, "
        f"{values_text(f, B.candidate('F').params)}, is {f['EXP24.window_pp_mm']:.2f} mm peak to peak "
        f"({f['EXP24.classification']}) against today's {today['EXP24.window_pp_mm']:.1f} mm. But the piston "
        f"then does not come to rest: held by the blocks, it rides on their spring while the relay keeps "
        f"switching the valves, a small oscillation of the rod within the blocks' deflection (p-p over the "
        f"last 0.3 s {f['EXP24.tail_pp_mm']:.2f} mm, {f['EXP24.stationary_spells']} stationary spells: the "
        "spells need the piston stuck).", "",
    ]


def rig(records) -> list[str]:
    """What the rig must have had that the model lacks."""
    grounded_settled = _n(records, lambda r: _ok(r, "EXP24 classification") and _grounded(r))
    return [
        "## What the rig must have had", "",
        "No grounded structure meets section 5.7's statements together: the ones that stop the cycle either "
        f"need a brake far stronger than its nominal force while sliding, or leave the rod oscillating on the "
        f"blocks' deflection instead of at rest ({grounded_settled} grounded sets end without a sustained cycle). "
        "For the rig to be stable and at rest near the target, with stationary spells on the way, something "
        "outside the brake must have absorbed the relay's switching once the piston was near the target:", "",
        "* a dead band in the rig's controller (its integer arithmetic on 12-bit readings, the feedback "
        "constants rounded to powers of two, section 5.3), which would hold both valves once the error is "
        "within a few counts; the model's relay switches on the sign of an exact error;",
        "* a position estimate that freezes while the piston is stationary (the rig integrated the "
        "tachometer, section 5.2, whose 0.5 mm/s resolution reads a creeping piston as still) rather than "
        "the model's exact transducer;",
        "* or a brake whose friction rises much more with speed than its calibration at rest suggests: the "
        "rough calibration of section 5.3 related screw turns to a force, not to a friction curve, and figure "
        "5.11's measured friction is not tabulated.", "",
        "Each is a change outside the plant's brake, so the brake is left at the structure it has and the "
        "scenarios say which one they use; EXP24 remains a reported miss.", "",
    ]
