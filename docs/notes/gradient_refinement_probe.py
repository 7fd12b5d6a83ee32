"""Session 18's gradient refinement of the shipped walk (calibration notebook).

`fit.fit_gradient` from `walk` in smooth mode (eps 0.3, the contact mode held), over
`fit_walk.trainables`, with truncated gradients, on the mean |stop torque| plus hinges that
keep the gait (speed, stance, double support, symmetry, trunk, staying up, torque); then the
best iterate in hard mode over 30 s (`assess_walk.walk_points`).

With `trust ROUNDS K LR [W]`: the same cost (horizon 5 s, truncation 1 s, speed weight 200), K
Adam steps a round from the last accepted point, kept only if the hard 30 s walk does not fall,
its time on a stop drops, its trunk stays within 10 deg and its speed within 0.06 m/s of 1.21;
else the learning rate halves. W > 0 adds W x `heel_first` and W x `regularity` to the cost and
heel-first landings >= 90 % and step asymmetry < 3 % to the acceptance test.

Usage: python docs/notes/gradient_refinement_probe.py HORIZON TRUNCATE ITERATIONS LR SPEED_W OUT
  e.g. 5 1.0 60 0.002 200 /tmp/refine (the notebook's run 3)
       python docs/notes/gradient_refinement_probe.py trust 8 10 0.002 (run 4)
       python docs/notes/gradient_refinement_probe.py trust 8 10 0.002 100 (run 5)
"""

import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fitting"))

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import optax  # noqa: E402

import fit_walk  # noqa: E402
import sbbw_jax  # noqa: E402
from assess_walk import walk_points  # noqa: E402
from sbbw_jax import analysis, fit  # noqa: E402


def problem_for(truncate, speed_weight, landing_weight=0.0):
    params = analysis.smooth(sbbw_jax.load_params("walk"), 0.3)
    weights = {"stops": 1.0, "speed": speed_weight, "upright": 100.0, "staying_up": 10.0,
               "stance": 20.0, "double_support": 20.0, "lean": 100.0, "torque": 1.0,
               "symmetry": 50.0}
    if landing_weight:
        weights |= {"heel_first": landing_weight, "regularity": landing_weight}
    return fit.make_problem(params, fit_walk.trainables(params), weights, truncate_s=truncate)


def main(horizon, truncate, iterations, learning_rate, speed_weight, out):
    problem = problem_for(truncate, speed_weight)
    result = fit.fit_gradient(problem, [(horizon, iterations)], learning_rate=learning_rate,
                              clip_norm=1.0, checkpoint_dir=out, checkpoint_every=10)
    for entry in result.history[::5]:
        print(entry["iteration"], f"{entry['cost']:.4f}",
              {k: round(v, 4) for k, v in entry["terms"].items()}, flush=True)
    best = sbbw_jax.with_config(result.best_params, hard=True)
    sbbw_jax.save_params(best, pathlib.Path(out) / "best_hard.json")
    for name, p in (("walk", sbbw_jax.load_params("walk")), ("best", best)):
        points = walk_points(p, 30.0)
        print(name, json.dumps(_summary(points)), flush=True)


def _summary(points):
    return {k: v for k, v in points.items() if not isinstance(v, list | dict)}


def trust(rounds, steps, learning_rate, landing_weight=0.0):
    problem = problem_for(1.0, 200.0, landing_weight)
    n = int(round(5.0 / float(problem.params.config.dt)))
    value_and_grad = eqx.filter_jit(jax.value_and_grad(lambda z: problem.evaluate(z, n)[0]))

    def hard_walk(z):
        params = sbbw_jax.with_config(problem.params_at(z, exact_start=False), hard=True)
        return walk_points(params, 30.0)

    accepted_z = jnp.zeros(problem.dim)
    accepted = hard_walk(accepted_z)
    print("start", json.dumps(_summary(accepted)), flush=True)
    for r in range(rounds):
        optimizer = optax.chain(optax.clip_by_global_norm(1.0), optax.adam(learning_rate))
        z, state = accepted_z, optimizer.init(accepted_z)
        for _ in range(steps):
            cost, grad = value_and_grad(z)
            update, state = optimizer.update(grad, state, z)
            z = optax.apply_updates(z, update)
        walk = hard_walk(z)
        ok = (not walk["fell"] and walk["max_abs_trunk_pitch_deg"] < 10.0
              and abs(walk["speed_mps"] - 1.21) < 0.06
              and walk["max_time_on_a_stop_fraction"] < accepted["max_time_on_a_stop_fraction"]
              and (not landing_weight or (walk["heel_first_fraction"] >= 0.9
                                          and walk["step_length_asymmetry"] < 0.03)))
        print(f"round {r}: lr {learning_rate:.4g}, smooth cost {float(cost):.3f}, hard: fell "
              f"{walk['fell']}, on a stop {walk['max_time_on_a_stop_fraction']:.4f}, speed "
              f"{walk['speed_mps']:.3f}, pitch {walk['max_abs_trunk_pitch_deg']:.2f}: "
              + ("accepted" if ok else "rejected"), flush=True)
        if ok:
            accepted_z, accepted = z, walk
        else:
            learning_rate *= 0.5
    print("final", json.dumps(_summary(accepted)), flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "trust":
        trust(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]),
              float(sys.argv[5]) if len(sys.argv) > 5 else 0.0)
    else:
        h, tr, it, lr, sw = (float(x) for x in sys.argv[1:6])
        main(h, tr, int(it), lr, sw, sys.argv[6])
