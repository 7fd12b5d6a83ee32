"""Does the slow variant (issue 3 point 3: f_PG 0.8, eta_PG 0.9) fall because of its start?

`start SET`: 30 s walking starts of SET at f 0.8 / eta 0.9, the start's speeds scaled on top of
Appendix B's rule (the default since session 23: every speed x (f_PG + 1) / (1.3 + 1)), by
leg-joint speeds and planted hip speed separately; "the nominal's speeds" undoes the rule (the
start as assessed before session 23).
`standing SET`: 30 s standing starts (the initiation pulse launches the walk) at several f_PG,
eta_PG, so that no nominal momentum is carried into the slow pattern.

Usage: python docs/notes/slow_start_probes.py start walk
       python docs/notes/slow_start_probes.py standing walk
(docs/notes/2026-12-12-calibration.md, session 23.)
"""

import argparse

import equinox as eqx
import jax.numpy as jnp

import sbbw_jax
from sbbw_jax import analysis

SLOW = (0.8, 0.9)


def at_pattern(params, f_pg, eta_pg):
    return eqx.tree_at(lambda p: (p.pattern.frequency, p.pattern.intensity), params,
                       (jnp.asarray(f_pg), jnp.asarray(eta_pg)))


def scaled_start(params, joints, hip):
    ini = params.initial
    return eqx.tree_at(lambda p: (p.initial.walking_speeds, p.initial.planted_hip_speed),
                       params, (ini.walking_speeds * joints, ini.planted_hip_speed * hip))


def report(label, params, kind="walking"):
    tr, m = analysis.walk(params, 30.0, kind=kind)
    how = f"falls at {m['fall_time_s']:.2f} s ({analysis.failure_mode(tr, params)})" \
        if m["fell"] else "walks 30 s"
    print(f"{label:34s} {how}, speed {analysis.fmt(m['speed_mps'])} m/s", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("start", "standing"))
    parser.add_argument("params", nargs="?", default="walk")
    args = parser.parse_args()
    base = sbbw_jax.load_params(args.params)
    if args.mode == "start":
        slow = at_pattern(base, *SLOW)
        rule = (SLOW[0] + 1) / (float(base.initial.speeds_frequency) + 1)
        cases = [("Appendix B rule (default)", 1, 1),
                 ("the nominal's speeds (before)", 1 / rule, 1 / rule),
                 ("nominal leg speeds, hip by the rule", 1 / rule, 1),
                 ("leg speeds by the rule, nominal hip", 1, 1 / rule)]
        cases += [(f"every speed x{s} of the nominal's", s / rule, s / rule)
                  for s in (0.7, 0.75, 0.85, 0.9)]
        for label, joints, hip in cases:
            report(label, scaled_start(slow, joints, hip))
    else:
        for f_pg, eta_pg in ((1.3, 1.2), (1.0, 1.0), (0.9, 0.95), SLOW):
            report(f"standing start, f {f_pg} eta {eta_pg}", at_pattern(base, f_pg, eta_pg),
                   kind="standing")


if __name__ == "__main__":
    main()
