"""The walking-knob branch of reproduce_walk.py after stage 6 (gk_COM x4, the three refinements),
run beside the main process's start-up searches, which it does not depend on. Written against
reproduce_walk.py at commit 636c887, whose REFINEMENTS were tuples (name, horizon, gens, sigma,
seed, lesion weight, pitch weight)."""
import json
import pathlib
import sys
import time

sys.path.insert(0, "fitting")
import numpy as np

import fit_walk
import reproduce_walk as rw
import search_walk

out = pathlib.Path("fitting/out/reproduce-full/refinements")
knobs = rw.times_knob(search_walk.load_knobs("fitting/out/reproduce-full/stage6-humanlike.npy"),
                      *rw.COM_GAIN_STEP)
stages, t0 = [], time.time()
for name, seconds, generations, sigma, seed, lw, pw in rw.REFINEMENTS:
    t = time.time()
    knobs = search_walk.search(seconds, fit_walk.humanlike, generations, knobs, sigma, seed,
                               out / f"{name}.npy", n_free=rw.REFINED_KNOBS, robust=rw.ROBUST,
                               lesion_weight=lw, pitch_weight=pw)
    h = json.loads((out / f"{name}.history.json").read_text())
    stages.append({"stage": name, "wall_s": round(time.time() - t, 1), "final_cost": h[-1]["best"]})
    print(stages[-1], file=sys.stderr, flush=True)
search_walk.export(knobs, out, start_from="fitting/records/2026-12-12-lesion2-init-notshipped.json")
theirs = search_walk.load_knobs(rw.SHIPPED_KNOBS)
summary = {"total_wall_s": round(time.time() - t0, 1), "stages": stages,
           "knob_distance_to_shipped": {"max_abs_unit": float(np.max(np.abs(knobs - theirs))),
                                        "rms_unit": float(np.sqrt(np.mean((knobs - theirs) ** 2)))}}
(out / "summary.json").write_text(json.dumps(summary, indent=1))
print(json.dumps(summary, indent=1))
