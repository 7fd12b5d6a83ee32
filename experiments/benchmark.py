"""Benchmark: the full SBBW step against MuJoCo (C) and MJX on a body of the same masses.

Measures, on this machine and in one run:

- our rollout of `--seconds` (default 10 s) as one jitted `lax.scan`: steps/s and real-time
  factor, for the final state only and with the whole trajectory recorded (`simulate`);
- the same rollouts under XLA's default runtime (`SBBW_JAX_XLA_CPU=0`: the loop run as a graph
  of small kernels, not compiled as one function; `sbbw_jax/_xla_cpu.py`), the baseline;
- vmapped batches (default 16, 128, 1024 environments) of `--batch-seconds`: env-steps/s, on
  JAX's one CPU device and split over one CPU device per core
  (`--xla_force_host_platform_device_count`, each device a slice of the batch);
- the reverse-mode gradient of a gait cost (-(final COM x) + mean squared trunk pitch, smooth
  thresholds) through `--seconds` with respect to the controller's parameters
  (`params.NEURAL_GROUPS`, what fits and P12 differentiate), from the paper's walking start
  and from a standing start with tonic TA/SO co-activation, and from the walking start with
  respect to every inexact parameter (anthropometry, muscles and contact too): time relative
  to the forward cost, XLA's peak buffer size and the worker's peak RSS;
- compile times (trace + lower + compile) of the rollout and of its gradient, cold, and the
  gradient's again from JAX's persistent compilation cache (`sbbw_jax.compile_cache`);
- float32 and float64 (each in its own worker process, so the x64 flag and the peak RSS are
  clean);
- MuJoCo (C) on `experiments/sbbw_biped.xml` at the same dt, one thread and two, and MJX on CPU
  for one scene and a batch: skipped with a note if `mujoco` / `mujoco-mjx` are not installed
  (`pip install -e ".[bench]"`); MuJoCo's two threads are also timed in turn with the largest
  split batch, in that batch's worker, so point 2's ratio compares calls on the same machine
  state;
- the arithmetic ceiling: FLOPs per step from XLA's cost analysis against a measured matmul
  GFLOP/s of this machine (XLA's matmul runs on every core), and the share of it that the
  largest batch (split over the devices, point 2's) and the single rollout (one core) reach.

Every number is the median of `--repeats` timed calls after one warm-up call, with
`block_until_ready`; the gradient and its forward are timed in alternation, so their ratio
compares calls made on the same machine state. Usage:

    python experiments/benchmark.py [--quick] [--json FILE] [--skip-mujoco] [--skip-mjx]
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
MJCF = HERE / "sbbw_biped.xml"


def _median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def _timed(fn, repeats):
    """Median wall time [s] of `fn()` over `repeats` calls, after one warm-up call."""
    return _timed_alternating((fn,), repeats)[0]


def _timed_alternating(fns, repeats):
    """Median wall time [s] of each of `fns` over `repeats` rounds that call each once in
    turn, after one warm-up call each: a ratio of two such times sees the same machine."""
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, ts in zip(fns, times, strict=True):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
    return [_median(ts) for ts in times]


def _peak_rss_mb():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ------------------------------------------------------------------------------------------
# Workers (each runs in its own process and prints one JSON object on its last line)
# ------------------------------------------------------------------------------------------


def _jax_setup(dtype):
    import jax

    jax.config.update("jax_enable_x64", dtype == "float64")
    return jax


def _compile(jax, fn, *args):
    """(compiled, seconds for trace + lower + compile)."""
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    return compiled, time.perf_counter() - t0


def _flops(compiled):
    cost = compiled.cost_analysis()
    if isinstance(cost, (list, tuple)):
        cost = cost[0] if cost else {}
    return float(cost.get("flops", float("nan"))) if cost else float("nan")


def _peak_bytes(compiled):
    """XLA's peak buffer estimate: arguments + outputs + temporaries (minus aliasing)."""
    mem = compiled.memory_analysis()
    if mem is None:
        return float("nan")
    return float(mem.argument_size_in_bytes + mem.output_size_in_bytes
                 + mem.temp_size_in_bytes - mem.alias_size_in_bytes)


def _standing(params):
    """The standing start of the issue: pattern generator and initiation pulse off, TA and SO
    at a tonic 0.1 m (the body moves for about 2 s, then settles)."""
    import equinox as eqx
    import jax.numpy as jnp

    from sbbw_jax.constants import SO, TA

    tonic = jnp.zeros(9).at[TA].set(0.1).at[SO].set(0.1)
    return eqx.tree_at(lambda p: (p.pattern.intensity, p.pattern.initiation_amplitude,
                                  p.motor.tonic), params,
                       (jnp.asarray(0.0), jnp.asarray(0.0), tonic))


def worker_forward(args):
    """Single rollouts, batches, FLOPs per step and the matmul rate, in `args.dtype`."""
    jax = _jax_setup(args.dtype)
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    import sbbw_jax
    from sbbw_jax.simulate import drive_sequence, n_steps_for, rollout

    params = sbbw_jax.paper_params()
    state = sbbw_jax.initial_state(params)
    dtype = state.t.dtype
    n = n_steps_for(params, args.seconds)
    drive = drive_sequence(None, n, dtype)
    result = {"dtype": str(dtype), "dt": params.config.dt, "steps": n, "seconds": args.seconds,
              "loop_as_one_function": sbbw_jax._xla_cpu.hoisting_enabled()}

    def final_state(p, s, d):
        return rollout(p, s, d, n)[0]

    def trajectory(p, s, d):
        return rollout(p, s, d, n)

    if not args.batches_only:
        compiled, result["compile_rollout_s"] = _compile(jax, final_state, params, state, drive)
        t = _timed(lambda: jax.block_until_ready(compiled(params, state, drive)), args.repeats)
        result["rollout_steps_per_s"] = n / t
        result["rollout_rtf"] = args.seconds / t
        compiled, result["compile_trajectory_s"] = _compile(jax, trajectory, params, state,
                                                            drive)
        t = _timed(lambda: jax.block_until_ready(compiled(params, state, drive)), args.repeats)
        result["trajectory_steps_per_s"] = n / t
    if args.rollout_only:
        return result

    # Batches: vmap over initial states (joint speeds perturbed), final state only; split over
    # the devices JAX sees (one slice each) when there are several.
    devices = jax.devices()
    sharding = jax.sharding.NamedSharding(jax.sharding.Mesh(np.asarray(devices), ("batch",)),
                                          jax.sharding.PartitionSpec("batch"))
    result["devices"] = len(devices)
    nb = n_steps_for(params, args.batch_seconds)
    bdrive = drive_sequence(None, nb, dtype)
    for batch in args.batches:
        noise = 0.05 * jax.random.normal(jax.random.PRNGKey(0), (batch, 9), dtype)
        states = jax.vmap(lambda e: eqx.tree_at(lambda s: s.plant.qd, state,
                                                state.plant.qd + e))(noise)
        fn = jax.vmap(lambda s: rollout(params, s, bdrive, nb)[0])
        if len(devices) > 1:  # each device its own slice, as `run_sweep(devices=...)` does
            states = jax.device_put(states, sharding)
            fn = jax.shard_map(fn, mesh=sharding.mesh, in_specs=sharding.spec,
                               out_specs=sharding.spec, check_vma=False)
        compiled, compile_s = _compile(jax, fn, states)
        t = _timed(lambda: jax.block_until_ready(compiled(states)),
                   max(1, args.repeats if batch <= 128 else args.repeats // 2))
        result[f"batch{batch}_env_steps_per_s"] = batch * nb / t
        result[f"batch{batch}_compile_s"] = compile_s
    if args.batches_only and len(devices) > 1 and not args.skip_mujoco and _have("mujoco"):
        # Point 2's ratio with the two timed in turn, so that both see the same machine state
        # (a split batch and MuJoCo's two threads measured minutes apart can meet different
        # spells of a shared machine: docs/notes/performance.md, sessions 23-25).
        model, n = _mujoco_model(args)
        t_ours, t_mujoco = _timed_alternating(
            (lambda: jax.block_until_ready(compiled(states)), _mujoco_two_threads(model, n)),
            args.repeats)
        result["alternated"] = {"batch": args.batches[-1],
                                "env_steps_per_s": args.batches[-1] * nb / t_ours,
                                "mujoco_env_steps_per_s_2threads": 2 * n / t_mujoco}
    if args.batches_only:
        return result

    # Arithmetic ceiling: XLA's FLOP count of one step against a measured matmul rate.
    step_compiled = jax.jit(lambda p, s: sbbw_jax.step(p, s)).lower(params, state).compile()
    result["flops_per_step"] = _flops(step_compiled)
    size = 1024
    a = jax.random.normal(jax.random.PRNGKey(1), (size, size), dtype)
    matmul = jax.jit(jnp.dot)
    t = _timed(lambda: matmul(a, a).block_until_ready(), args.repeats)
    result["matmul_gflops"] = 2 * size**3 / t / 1e9
    result["peak_rss_mb"] = _peak_rss_mb()
    return result


# name -> (start, parameters differentiated): the controller's (the target) or every one
GRADIENT_CASES = {"walking": ("walking", "controller"), "standing": ("standing", "controller"),
                  "walking, every parameter": ("walking", "all")}


def worker_gradient(args):
    """Reverse-mode gradient of a gait cost through `args.seconds`, smooth thresholds."""
    jax = _jax_setup(args.dtype)
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    import sbbw_jax
    from sbbw_jax.params import neural_filter
    from sbbw_jax.simulate import drive_sequence, is_checkpointed, n_steps_for, rollout

    cache = tempfile.TemporaryDirectory(prefix="sbbw-bench-cache-")  # for the warm-cache row
    jax.config.update("jax_compilation_cache_dir", cache.name)

    base = sbbw_jax.with_config(sbbw_jax.paper_params(), hard=False)
    n = n_steps_for(base, args.seconds)
    result = {"dtype": str(jnp.result_type(float)), "steps": n, "seconds": args.seconds,
              "checkpoint_every": base.config.checkpoint_every,
              "checkpointed": is_checkpointed(base, n)}
    for case, (start, wrt) in GRADIENT_CASES.items():
        params = base if start == "walking" else _standing(base)
        state = sbbw_jax.initial_state(params, start)
        drive = drive_sequence(None, n, state.t.dtype)
        diff, static = eqx.partition(
            params, neural_filter(params) if wrt == "controller" else eqx.is_inexact_array)

        def cost(diff, s, d):
            final, out = rollout(eqx.combine(diff, static), s, d, n)
            del final
            return -out.com[-1, 0] + jnp.mean(out.q[:, 2] ** 2)

        fwd, compile_fwd = _compile(jax, cost, diff, state, drive)
        grad, compile_grad = _compile(jax, jax.value_and_grad(cost), diff, state, drive)
        jax.clear_caches()  # the same compile again: loaded from the persistent cache
        compile_grad_warm = _compile(jax, jax.value_and_grad(cost), diff, state, drive)[1]
        t_fwd, t_grad = _timed_alternating(
            (lambda: fwd(diff, state, drive).block_until_ready(),
             lambda: jax.block_until_ready(grad(diff, state, drive))), args.repeats)
        value, g = grad(diff, state, drive)
        leaves = jax.tree_util.tree_leaves(g)
        finite = bool(all(bool(jnp.all(jnp.isfinite(x))) for x in leaves))
        norm = float(np.sqrt(sum(np.sum(np.asarray(x, np.float64) ** 2) for x in leaves)))
        result[case] = {
            "forward_s": t_fwd, "gradient_s": t_grad, "ratio": t_grad / t_fwd,
            "compile_forward_s": compile_fwd, "compile_gradient_s": compile_grad,
            "compile_gradient_warm_cache_s": compile_grad_warm,
            "xla_peak_mb": _peak_bytes(grad) / 2**20, "finite": finite, "grad_norm": norm,
            "cost": float(value),
        }
    result["peak_rss_mb"] = _peak_rss_mb()
    return result


def _mujoco_model(args):
    """(MuJoCo model of `MJCF` at `args.dt`, steps in `args.seconds`)."""
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(MJCF))
    model.opt.timestep = args.dt
    return model, int(round(args.seconds / args.dt))


def _mujoco_two_threads(model, n):
    """A call that steps two MjData of `model` `n` steps each, one Python thread each."""
    import threading

    import mujoco

    datas = [mujoco.MjData(model) for _ in range(2)]

    def run(d):  # mj_step releases the GIL, so two Python threads step in parallel
        mujoco.mj_resetData(model, d)
        mujoco.mj_step(model, d, nstep=n)

    def two():
        threads = [threading.Thread(target=run, args=(d,)) for d in datas]
        for th in threads:
            th.start()
        for th in threads:
            th.join()

    return two


def worker_mujoco(args):
    """MuJoCo (C): one thread (mj_step with nstep) and two threads (each its own MjData)."""
    import mujoco

    model, n = _mujoco_model(args)
    data = mujoco.MjData(model)

    def single():
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data, nstep=n)

    t = _timed(single, args.repeats)
    result = {"version": mujoco.__version__, "steps": n, "steps_per_s_1thread": n / t,
              "contacts_at_end": int(data.ncon), "hip_height_end": float(data.qpos[1])}
    t = _timed(_mujoco_two_threads(model, n), args.repeats)
    result["env_steps_per_s_2threads"] = 2 * n / t
    return result


def _mjx_setup(args):
    import jax
    import mujoco
    from mujoco import mjx

    model = mujoco.MjModel.from_xml_path(str(MJCF))
    model.opt.timestep = args.dt
    mx = mjx.put_model(model)
    d0 = mjx.put_data(model, mujoco.MjData(model))

    def roll(d, n):
        return jax.lax.scan(lambda d, _: (mjx.step(mx, d), None), d, None, length=n)[0].qpos

    return jax, model, d0, roll


def worker_mjx(args):
    """MJX on CPU, one scene: a jitted scan of mjx.step, float32."""
    jax, model, d0, roll = _mjx_setup(args)
    n = int(round(args.mjx_seconds / args.dt))
    compiled, compile_s = _compile(jax, lambda d: roll(d, n), d0)
    t = _timed(lambda: compiled(d0).block_until_ready(), args.repeats)
    return {"steps": n, "steps_per_s": n / t, "compile_s": compile_s}


def worker_mjx_batch(args):
    """MJX on CPU, a vmapped batch of `--mjx-batch` scenes (its own process: running it after
    the single-scene executable in one process deadlocked XLA's CPU runtime here)."""
    jax, model, d0, roll = _mjx_setup(args)
    nb = max(1, int(round(args.mjx_seconds / args.dt)) // 10)
    noise = 0.05 * jax.random.normal(jax.random.PRNGKey(0), (args.mjx_batch, model.nv))
    ds = jax.vmap(lambda e: d0.replace(qvel=d0.qvel + e))(noise)
    compiled, compile_s = _compile(jax, jax.vmap(lambda d: roll(d, nb)), ds)
    t = _timed(lambda: compiled(ds).block_until_ready(), max(1, args.repeats // 2))
    return {"batch": args.mjx_batch, "batch_steps": nb,
            "batch_env_steps_per_s": args.mjx_batch * nb / t, "batch_compile_s": compile_s}


WORKERS = {"forward": worker_forward, "gradient": worker_gradient, "mujoco": worker_mujoco,
           "mjx": worker_mjx, "mjx_batch": worker_mjx_batch}


# ------------------------------------------------------------------------------------------
# Driver
# ------------------------------------------------------------------------------------------


def _spawn(kind, args, extra=(), env_extra=None):
    cmd = [sys.executable, __file__, "--worker", kind, "--seconds", str(args.seconds),
           "--batch-seconds", str(args.batch_seconds), "--repeats", str(args.repeats),
           "--batches", *map(str, args.batches), "--dt", str(args.dt),
           "--mjx-seconds", str(args.mjx_seconds), "--mjx-batch", str(args.mjx_batch),
           *(["--skip-mujoco"] if args.skip_mujoco else []), *extra]
    env = dict(os.environ)
    env.pop("JAX_COMPILATION_CACHE_DIR", None)  # compiles are measured cold (the gradient
    # worker's warm-cache row uses a cache of its own)
    if kind in ("mujoco",):
        env.pop("XLA_FLAGS", None)
    if kind.startswith("mjx"):  # MJX runs under JAX's default runtime (hoisted, it hung here)
        env["SBBW_JAX_XLA_CPU"] = "0"
    env.update(env_extra or {})
    if env.get("SBBW_JAX_XLA_CPU") == "0":  # this process's import of sbbw_jax added the flag
        from sbbw_jax import _xla_cpu

        env["XLA_FLAGS"] = env.get("XLA_FLAGS", "").replace(_xla_cpu.FLAG, "").strip()
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env,
                              timeout=args.worker_timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {args.worker_timeout:g} s"}
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stderr or proc.stdout).strip().splitlines()
                 if "import warp" not in ln and "import mujoco_warp" not in ln]
        return {"error": " | ".join(lines[-3:])}
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["worker_wall_s"] = wall
    return out


def _have(module):
    import importlib.util

    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def _fmt(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if x != x:  # nan
        return "nan"
    if abs(x) >= 1e4:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def _table(results, args):
    rows = []  # (measurement, value, unit, ratio, target)
    mj = results.get("mujoco", {})
    mj1 = mj.get("steps_per_s_1thread")
    mj2 = mj.get("env_steps_per_s_2threads")

    def ratio(x, ref):
        return f"{x / ref:.2f}x" if (x and ref) else "-"

    for dtype in args.dtypes:
        f = results.get(f"forward_{dtype}", {})
        base = results.get(f"baseline_{dtype}", {})
        g = results.get(f"gradient_{dtype}", {})
        if "error" in f:
            rows.append((f"[{dtype}] forward worker failed", f["error"], "", "", ""))
        else:
            sps = f.get("rollout_steps_per_s")
            rows += [
                (f"[{dtype}] rollout {args.seconds:g} s, final state", sps, "steps/s",
                 ratio(sps, mj1) + " MuJoCo-C 1 thr", ">= 1.0x (aim 2x)"),
                (f"[{dtype}] rollout real-time factor", f.get("rollout_rtf"), "x real time",
                 "", ""),
                (f"[{dtype}] rollout {args.seconds:g} s, trajectory recorded",
                 f.get("trajectory_steps_per_s"), "steps/s",
                 ratio(f.get("trajectory_steps_per_s"), mj1) + " MuJoCo-C 1 thr", ""),
                (f"[{dtype}] loop compiled as one function (sbbw_jax._xla_cpu)",
                 str(f.get("loop_as_one_function")), "", "", ""),
            ]
            if base and "error" not in base:
                bsps = base.get("rollout_steps_per_s")
                rows += [
                    (f"[{dtype}] baseline: rollout, XLA's default runtime", bsps, "steps/s",
                     ratio(sps, bsps) + " speed-up", ""),
                    (f"[{dtype}] baseline: trajectory recorded",
                     base.get("trajectory_steps_per_s"), "steps/s",
                     ratio(f.get("trajectory_steps_per_s"), base.get("trajectory_steps_per_s"))
                     + " speed-up", ""),
                    (f"[{dtype}] baseline: compile rollout", base.get("compile_rollout_s"), "s",
                     "", ""),
                ]
            sharded = results.get(f"sharded_{dtype}", {})
            for b in args.batches:
                v = f.get(f"batch{b}_env_steps_per_s")
                rows.append((f"[{dtype}] vmap batch {b}, {args.batch_seconds:g} s", v,
                             "env-steps/s", ratio(v, mj2) + " MuJoCo-C 2 thr",
                             ">= 5x" if b == 1024 else ""))
                v2 = sharded.get(f"batch{b}_env_steps_per_s")
                if v2:
                    rows.append((f"[{dtype}] vmap batch {b}, split over "
                                 f"{sharded.get('devices')} CPU devices", v2, "env-steps/s",
                                 ratio(v2, mj2) + " MuJoCo-C 2 thr",
                                 ">= 5x" if b == 1024 else ""))
            alt = sharded.get("alternated")
            if alt:
                rows.append((f"[{dtype}] vmap batch {alt['batch']}, split, timed in turn with "
                             f"MuJoCo-C 2 thr ({_fmt(alt['mujoco_env_steps_per_s_2threads'])} "
                             f"env-steps/s)", alt["env_steps_per_s"], "env-steps/s",
                             ratio(alt["env_steps_per_s"], alt["mujoco_env_steps_per_s_2threads"])
                             + " MuJoCo-C 2 thr", ">= 5x" if alt["batch"] == 1024 else ""))
            rows += [
                (f"[{dtype}] compile: rollout", f.get("compile_rollout_s"), "s", "", "< 15 s"),
                (f"[{dtype}] compile: rollout + trajectory", f.get("compile_trajectory_s"),
                 "s", "", ""),
                (f"[{dtype}] compile: vmap batch {args.batches[-1]}",
                 f.get(f"batch{args.batches[-1]}_compile_s"), "s", "", ""),
            ]
            flops, gf = f.get("flops_per_step"), f.get("matmul_gflops")
            ceiling = gf * 1e9 / flops if flops and gf else None
            largest = args.batches[-1]
            split_rate = sharded.get(f"batch{largest}_env_steps_per_s")
            batch_rate = split_rate or f.get(f"batch{largest}_env_steps_per_s")

            def share(rate):
                return f"{rate / ceiling:.1%} of ceiling" if (rate and ceiling) else "-"

            rows += [
                (f"[{dtype}] XLA FLOPs per step", flops, "FLOP", "", ""),
                (f"[{dtype}] matmul 1024^2 (this machine, every core)", gf, "GFLOP/s", "", ""),
                (f"[{dtype}] arithmetic ceiling", ceiling, "steps/s", "", ""),
                (f"[{dtype}] share of the ceiling: vmap batch {largest}"
                 + (", split over devices" if split_rate else ""), batch_rate, "env-steps/s",
                 share(batch_rate),
                 ">= 10 %" if largest == 1024 else ""),
                (f"[{dtype}] share of the ceiling: rollout (one core)", sps, "steps/s",
                 share(sps), ""),
            ]
        if "error" in g:
            rows.append((f"[{dtype}] gradient worker failed", g["error"], "", "", ""))
        else:
            for start, (_, wrt) in GRADIENT_CASES.items():
                s = g.get(start, {})
                rows += [
                    (f"[{dtype}] grad {args.seconds:g} s ({start}): forward", s.get("forward_s"),
                     "s", "", ""),
                    (f"[{dtype}] grad {args.seconds:g} s ({start}): value_and_grad",
                     s.get("gradient_s"), "s", f"{s.get('ratio', float('nan')):.2f}x forward",
                     "<= 4x" if wrt == "controller" else ""),
                    (f"[{dtype}] grad ({start}): finite, |grad|",
                     f"{s.get('finite')}, {_fmt(s.get('grad_norm'))}", "", "", "finite"),
                    (f"[{dtype}] grad ({start}): XLA peak buffers", s.get("xla_peak_mb"), "MB",
                     "", "< 2048 MB"),
                    (f"[{dtype}] compile: gradient ({start})", s.get("compile_gradient_s"), "s",
                     "", "< 30 s"),
                    (f"[{dtype}] compile: gradient ({start}), warm persistent cache",
                     s.get("compile_gradient_warm_cache_s"), "s", "trace + lower + load", ""),
                ]
            rows.append((f"[{dtype}] gradient worker peak RSS", g.get("peak_rss_mb"), "MB", "",
                         "< 2048 MB"))
            if "checkpointed" in g:
                plan = (f"jax.checkpoint chunks of {g['checkpoint_every']}" if g["checkpointed"]
                        else "a plain scan")
                rows.append((f"[{dtype}] grad: rollout checkpointing", plan, "", "", ""))
    if "skipped" in mj:
        rows.append(("MuJoCo (C)", mj["skipped"], "", "", ""))
    elif "error" in mj:
        rows.append(("MuJoCo (C) failed", mj["error"], "", "", ""))
    else:
        rows += [
            (f"MuJoCo {mj.get('version')} (C), 1 thread, {args.seconds:g} s", mj1, "steps/s",
             "1.00x", ""),
            ("MuJoCo (C), 2 threads", mj2, "env-steps/s", ratio(mj2, mj1) + " 1 thr", ""),
        ]
    mx = results.get("mjx", {})
    if "skipped" in mx:
        rows.append(("MJX (CPU)", mx["skipped"], "", "", ""))
    elif "error" in mx:
        rows.append(("MJX failed", mx["error"], "", "", ""))
    elif mx:
        rows += [
            (f"MJX (CPU, float32), 1 scene, {mx['steps']} steps", mx.get("steps_per_s"),
             "steps/s", ratio(mx.get("steps_per_s"), mj1) + " MuJoCo-C 1 thr", ""),
            (f"MJX (CPU), vmap batch {mx.get('batch')}, {mx.get('batch_steps')} steps",
             mx.get("batch_env_steps_per_s"), "env-steps/s",
             ratio(mx.get("batch_env_steps_per_s"), mj2) + " MuJoCo-C 2 thr", ""),
            ("MJX compile: 1 scene / batch",
             f"{_fmt(mx.get('compile_s'))} / {_fmt(mx.get('batch_compile_s'))}", "s", "", ""),
        ]
        if "batch_error" in mx:
            rows.append(("MJX batch failed", mx["batch_error"], "", "", ""))
    widths = [max(len(_fmt(r[i])) for r in rows) for i in range(5)]
    head = ("measurement", "value", "unit", "ratio", "target")
    widths = [max(w, len(h)) for w, h in zip(widths, head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)),
             "  ".join("-" * w for w in widths)]
    for r in rows:
        cells = [_fmt(c) for c in r]
        lines.append("  ".join(c.rjust(w) if i == 1 else c.ljust(w)
                               for i, (c, w) in enumerate(zip(cells, widths))))
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="single rollout length [s]")
    parser.add_argument("--batch-seconds", type=float, default=1.0, help="batched rollouts [s]")
    parser.add_argument("--batches", type=int, nargs="+", default=[16, 128, 1024])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--dtypes", nargs="+", default=["float32", "float64"])
    parser.add_argument("--dt", type=float, default=None, help="MuJoCo timestep (default: ours)")
    parser.add_argument("--mjx-seconds", type=float, default=1.0)
    parser.add_argument("--mjx-batch", type=int, default=1024)
    parser.add_argument("--worker-timeout", type=float, default=1800.0,
                        help="seconds before a worker process is abandoned")
    parser.add_argument("--skip-mujoco", action="store_true")
    parser.add_argument("--skip-mjx", action="store_true")
    parser.add_argument("--skip-gradient", action="store_true")
    parser.add_argument("--skip-baseline", action="store_true",
                        help="skip the rollout under XLA's default runtime (SBBW_JAX_XLA_CPU=0)")
    parser.add_argument("--skip-sharded", action="store_true",
                        help="skip the batches split over one CPU device per core")
    parser.add_argument("--rollout-only", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--batches-only", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true",
                        help="2 s rollouts, 0.2 s batches, 3 repeats (a smoke run)")
    parser.add_argument("--json", default=None, help="also write all numbers to this file")
    parser.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    parser.add_argument("--dtype", default="float64", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.quick:
        args.seconds, args.batch_seconds, args.repeats = 2.0, 0.2, 3
        args.mjx_seconds = 0.2
    if args.dt is None:
        from sbbw_jax.params import Config

        args.dt = Config().dt
    if args.worker:
        print(json.dumps(WORKERS[args.worker](args)))
        return

    results = {"machine": {"loadavg_start": os.getloadavg()}}
    for dtype in args.dtypes:
        print(f"running forward ({dtype}) ...", file=sys.stderr, flush=True)
        results[f"forward_{dtype}"] = _spawn("forward", args, ("--dtype", dtype))
        if not args.skip_baseline:
            print(f"running the baseline rollout ({dtype}, XLA's default runtime) ...",
                  file=sys.stderr, flush=True)
            results[f"baseline_{dtype}"] = _spawn("forward", args,
                                                  ("--dtype", dtype, "--rollout-only"),
                                                  {"SBBW_JAX_XLA_CPU": "0"})
        if not args.skip_sharded and (os.cpu_count() or 1) > 1:
            print(f"running batches split over {os.cpu_count()} CPU devices ({dtype}) ...",
                  file=sys.stderr, flush=True)
            count = f"--xla_force_host_platform_device_count={os.cpu_count()}"
            flags = f"{os.environ.get('XLA_FLAGS', '')} {count}".strip()
            results[f"sharded_{dtype}"] = _spawn("forward", args,
                                                 ("--dtype", dtype, "--batches-only"),
                                                 {"XLA_FLAGS": flags})
        if not args.skip_gradient:
            print(f"running gradient ({dtype}) ...", file=sys.stderr, flush=True)
            results[f"gradient_{dtype}"] = _spawn("gradient", args, ("--dtype", dtype))
    if args.skip_mujoco:
        results["mujoco"] = {"skipped": "skipped (--skip-mujoco)"}
    elif not _have("mujoco"):
        results["mujoco"] = {"skipped": "skipped: mujoco not installed "
                                        "(pip install -e '.[bench]')"}
    else:
        print("running MuJoCo (C) ...", file=sys.stderr, flush=True)
        results["mujoco"] = _spawn("mujoco", args)
    if args.skip_mujoco or args.skip_mjx:
        results["mjx"] = {"skipped": "skipped (--skip-mjx)"}
    elif not (_have("mujoco") and _have("mujoco.mjx")):
        results["mjx"] = {"skipped": "skipped: mujoco-mjx not installed "
                                     "(pip install -e '.[bench]')"}
    else:
        print("running MJX (CPU) ...", file=sys.stderr, flush=True)
        results["mjx"] = _spawn("mjx", args)
        if "error" not in results["mjx"]:
            batch = _spawn("mjx_batch", args)
            results["mjx"].update(batch if "error" not in batch
                                  else {"batch_error": batch["error"]})
    load = os.getloadavg()
    results["machine"].update(cpu_count=os.cpu_count(), loadavg_end=load)
    print(f"sbbw_jax benchmark: {os.cpu_count()} CPU cores, dt = {args.dt * 1e3:g} ms, "
          f"median of {args.repeats}; load average at the end {load[0]:.1f} (timings are only "
          f"comparable on an otherwise idle machine)")
    print(_table(results, args))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
