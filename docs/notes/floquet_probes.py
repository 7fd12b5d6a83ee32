"""Probes of the notebook 2026-12-12-floquet.md (float64, shipped `walk` set).

  python docs/notes/floquet_probes.py differences   # hypotheses 1 and 2: central differences
  python docs/notes/floquet_probes.py residual      # hypothesis 3: section residuals
  python docs/notes/floquet_probes.py secant        # hypothesis 3: period-interpolated map
  python docs/notes/floquet_probes.py full          # session 6: the whole section vector
  python docs/notes/floquet_probes.py full commensurate    # ... with dt giving whole strides
  python docs/notes/floquet_probes.py surrogate tactile|reflex   # ... with smooth tangents
  python docs/notes/floquet_probes.py kicks         # session 6: finite kicks, float64
  python docs/notes/floquet_probes.py growth        # session 6: power-iteration estimate
  python docs/notes/floquet_probes.py mode [COUNT]  # session 7: the leading eigenvector
      (session 8: `mode 12`, the 12 largest multipliers, each with its hip x speed entry)
  python docs/notes/floquet_probes.py scan NAME F...  # session 7: one value scaled by each F
      (NAME: gk1, gk2, gb1, gb2, ia1, f2_1, xref, b_hip, b_all; e.g. `scan b_hip 0.7 1.5 2 3`; an
      argument OTHER=F scales OTHER by F first, in the nominal too: `scan gb1 1.5 gk1=1.1`)
  python docs/notes/floquet_probes.py grid NAME=F,F,... NAME=F,...  # session 7: sections 30-50
  python docs/notes/floquet_probes.py ritz          # session 7: subspace iteration vs ARPACK
"""

import functools
import sys

import jax

jax.config.update("jax_enable_x64", True)
import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import jax.tree_util as jtu  # noqa: E402
import numpy as np  # noqa: E402

import sbbw_jax  # noqa: E402
import sbbw_jax._numerics as nx  # noqa: E402
from sbbw_jax import body as body_  # noqa: E402
from sbbw_jax import contact, floquet, reflex  # noqa: E402
from sbbw_jax.params import with_config  # noqa: E402
from sbbw_jax.validate import mark_invalid  # noqa: E402

PARAMS = sbbw_jax.load_params("walk")
if sys.argv[2:3] == ["commensurate"]:  # dt such that a stride is a whole number of steps
    PARAMS = with_config(PARAMS, dt=1 / (float(PARAMS.pattern.frequency) * round(
        1 / (float(PARAMS.pattern.frequency) * PARAMS.config.dt))))
N = floquet.stride_steps(PARAMS)


def held_map(state):
    """The stride map of sessions 1-5: plant vector only, delay lines and anchors held."""
    def fn(x):
        s = eqx.tree_at(lambda s: s.plant, state, floquet.plant_from_vector(state.plant, x))
        return floquet.plant_vector(floquet.advance(PARAMS, s, N).plant)
    return fn


def section(strides):
    states = floquet._sections(jax.tree.map(lambda x: x[None], PARAMS), N, strides)
    return jtu.tree_map(lambda a: a[0], states)


def radii(jac, k=6):
    lam = np.linalg.eigvals(np.asarray(jac))
    return np.round(np.sort(np.abs(lam))[::-1][:k], 3)


def contact_x(plant):
    return body_.kinematics(PARAMS.body, plant.q, plant.qd).position[7:, 0]


def moved_anchor_map(state):
    """The stride map with each contact anchor moved with its contact point."""
    def fn(x):
        plant = floquet.plant_from_vector(state.plant, x)
        anchor = state.contact.anchor + contact_x(plant) - contact_x(state.plant)
        s = eqx.tree_at(lambda s: (s.plant, s.contact.anchor), state, (plant, anchor))
        return floquet.plant_vector(floquet.advance(PARAMS, s, N).plant)
    return fn


def differences():
    for strides in (4, 12, 24):
        s = jtu.tree_map(lambda a: a[strides - 1], section(strides))
        x0 = floquet.plant_vector(s.plant)
        for label, fn in (("anchors held", held_map(s)),
                          ("anchors moved", moved_anchor_map(s))):
            batched = jax.jit(jax.vmap(fn))
            for h in (1e-3, 1e-4, 1e-5, 1e-6):
                e = jnp.eye(57) * h
                out = batched(jnp.concatenate([x0 + e, x0 - e]))
                print(f"{strides} strides, {label}, h {h:g}: |multipliers| "
                      f"{radii((out[:57] - out[57:]).T / (2 * h))}")
            print(f"{strides} strides, {label}, autodiff: |multipliers| "
                  f"{radii(jax.jacfwd(fn)(x0))}")


def residual():
    x = np.asarray(jax.vmap(floquet.plant_vector)(section(30).plant))
    step = np.linalg.norm(x[1:] - x[:-1], axis=1)
    print("|x_k+1 - x_k| for k = 5..28:", np.round(step[5:29], 3), " |x| about",
          np.round(np.linalg.norm(x[-1]), 2))
    names = ([f"q{i}" for i in range(1, 9)] + [f"qd{i}" for i in range(9)]
             + [f"a{i}" for i in range(36)] + [f"cb{i}" for i in range(4)])
    d = x[26] - x[25]
    print("largest components of x_26 - x_25:",
          [(names[i], round(float(d[i]), 3)) for i in np.argsort(-np.abs(d))[:6]])


def secant():
    period = 1.0 / float(PARAMS.pattern.frequency) / PARAMS.config.dt  # steps, fractional
    whole, frac = int(np.floor(period)), period - np.floor(period)
    s = jtu.tree_map(lambda a: a[19], section(20))

    def stride(x):  # the end interpolated at the exact period
        a = floquet.advance(PARAMS, eqx.tree_at(
            lambda t: t.plant, s, floquet.plant_from_vector(s.plant, x)), whole)
        b, _ = sbbw_jax.step(PARAMS, a)
        return (1 - frac) * floquet.plant_vector(a.plant) + frac * floquet.plant_vector(b.plant)

    batched = jax.jit(jax.vmap(stride))
    x = floquet.plant_vector(s.plant)
    for k in range(6):
        x1 = batched(x[None])[0]
        print(f"iteration {k}: residual {float(jnp.linalg.norm(x1 - x) / jnp.linalg.norm(x)):.4f}")
        x = x1
    scale = jnp.maximum(jnp.abs(x), 0.05)
    base = batched(x[None])[0]
    for sigma in (1e-6, 1e-4, 1e-3, 3e-3, 1e-2):
        dx = np.asarray(jax.random.normal(jax.random.PRNGKey(0), (400, 57)) * sigma * scale)
        dy = np.asarray(batched(x + dx) - base)
        jac, *_ = np.linalg.lstsq(dx, dy, rcond=None)
        misfit = np.linalg.norm(dx @ jac - dy) / np.linalg.norm(dy)
        print(f"sigma {sigma:g}: |multipliers| {radii(jac.T, 5)}, misfit {misfit:.3f}")


def full(sections=(10, 20, 30)):
    """Largest multipliers of the whole section vector's map against the held-history map."""
    states = section(max(sections) + 1)
    for k in sections:
        s = jtu.tree_map(lambda a, k=k: a[k], states)
        z = jax.vmap(floquet.section_vector)(jtu.tree_map(lambda a, k=k: a[k - 5:k + 2], states))
        x = z[:, :floquet.PLANT_SIZE]
        full_map = floquet.stride_map(PARAMS, s, N)
        lam = floquet.multipliers(None, z[5], jax.jit(
            lambda v, f=full_map, z0=z[5]: jax.jvp(lambda y: f(y)[0], (z0,), (v,))[1]))
        def change(v):  # stride-to-stride residual
            return np.round(np.linalg.norm(np.diff(v, axis=0), axis=1)
                            / np.linalg.norm(v[1:], axis=1), 4)
        print(f"section {k}: whole map |multipliers| {np.round(np.abs(lam), 4)}, held map "
              f"{radii(jax.jacfwd(held_map(s))(x[5]))}; residual of the last 6 strides, "
              f"plant {change(x)}, whole {change(z)}")


@jax.custom_jvp
def _hard_step(x, width):
    return (x > 0).astype(x.dtype)


@_hard_step.defjvp
def _hard_step_jvp(primals, tangents):  # the logistic's slope: a switch's time shift, spread
    x, width = primals
    s = jax.nn.sigmoid(x / width)
    return _hard_step(x, width), s * (1 - s) / width * tangents[0]


def surrogate(which):
    """Whole-map multipliers with hard switches whose tangents are smooth at width eps x scale:
    the tactile receptor (force scale 1 N) or the presynaptic-inhibition thresholds (0.01 rad)."""
    def step(x, width, hard):
        return _hard_step(x, jnp.broadcast_to(jnp.asarray(width, x.dtype), x.shape)) if hard \
            else nx.step(x, width, hard)
    if which == "tactile":
        def tactile(contact_params, smoothing, hard, force):
            per_foot = force[:, 1].reshape(2, 2).sum(axis=1)
            return step(per_foot - contact_params.tactile_threshold, smoothing.force, hard)
        contact.tactile = tactile
    else:
        def presynaptic_inhibition(reflex_params, smoothing, hard, theta):
            return -nx.einsum("lj,mj->lm", step(theta - reflex_params.threshold,
                                                smoothing.angle, hard), reflex_params.weights)
        reflex.presynaptic_inhibition = presynaptic_inhibition
    s = jtu.tree_map(lambda a: a[30], section(31))
    z0 = floquet.section_vector(s)

    @functools.partial(jax.jit)
    def jvp(eps, v):
        p = eqx.tree_at(lambda q: q.smoothing.eps, PARAMS, eps)
        def fn(z):
            return floquet.section_vector(floquet.advance(p, floquet.state_from_section(s, z), N))
        return jax.jvp(fn, (z0,), (v,))[1]
    for eps in (0.01, 3.0, 10.0, 30.0, 100.0):
        lam = floquet.multipliers(None, z0, lambda v, e=eps: jvp(jnp.asarray(e), v))
        print(f"{which} tangents at eps {eps:g}: |multipliers| {np.round(np.abs(lam), 4)}")


def tangent_growth(params, n_steps: int, section: int = 12, strides: int = 6, seed: int = 0):
    """Power-iteration estimate of the largest |multiplier|, traceable (vmap it over sets).

    A random unit tangent of the plant state at section `section` of the walking start (t =
    section n_steps dt) is carried `strides` strides by `jax.jvp` through the whole stride
    map; returns the geometric mean of its norm's growth a stride over the last `strides` - 1
    (the first stride turns it towards the leading direction). Costs `section` strides plus
    `strides` tangent strides; `n_steps` (static) is `stride_steps(params)`.
    """
    start = mark_invalid(params, sbbw_jax.initial_state(params, "walking"))
    state = floquet.advance(params, start, section * n_steps)
    z0 = floquet.section_vector(state)
    v = jax.random.normal(jax.random.PRNGKey(seed), (floquet.PLANT_SIZE,), z0.dtype)
    v = jnp.zeros_like(z0).at[:floquet.PLANT_SIZE].set(v / jnp.linalg.norm(v))

    def later_sections(z):
        def body(s, _):
            s2 = floquet.advance(params, s, n_steps)
            return s2, floquet.section_vector(s2)
        return jax.lax.scan(body, floquet.state_from_section(state, z), None,
                            length=strides)[1]

    norms = jnp.linalg.norm(jax.jvp(later_sections, (z0,), (v,))[1], axis=-1)
    return (norms[-1] / norms[0]) ** (1.0 / (strides - 1))


def growth():
    """tangent_growth of the F1 variants (one vmapped batch) against F1's Arnoldi radii."""
    import json

    from sbbw_jax import sweep
    sens = sweep.sensitivity_axis()
    les = sweep.lesion_axis(["no_com_loop", "weak_trunk_loop", "weak_i2", "no_reflex"])
    batch = jax.tree.map(lambda x, y: jnp.concatenate([x, y]),
                         sweep.grid_members(PARAMS, [sens]).params,
                         sweep.grid_members(PARAMS, [les]).params)
    f1 = json.load(open("experiments/out/F1/result.json"))["variants"]
    for strides in (4, 6, 8):
        g = jax.jit(jax.vmap(lambda q, s=strides: tangent_growth(q, N, 12, s)))(batch)
        print(f"{strides} strides:", ", ".join(
            f"{r['variant']} {float(x):.3f} (F1 {r['spectral_radius']:.3f})"
            for r, x in zip(f1, g)))


def kicks():
    r = floquet.orbit_response(PARAMS, section=30, strides=16, amplitudes=(1e-8, 1e-6, 1e-3, 1e-2))
    print("unkicked stride-to-stride change:", np.round(r["jitter"], 4))
    for a, dev, fell in zip(r["amplitudes"], r["deviation"], r["fell"]):
        med = np.median(dev, axis=0)
        print(f"kick {a:g}: {fell.sum()}/{fell.size} fell; median deviation by stride "
              f"{np.array2string(med, precision=2)}; growth a stride "
              f"{(med[-1] / med[0]) ** (1 / (len(med) - 1)):.3f}")


def _jitted_stride_jvp(params, state):
    z0 = floquet.section_vector(state)
    fn = floquet.stride_map(params, state, N)
    return z0, jax.jit(lambda v: jax.jvp(lambda y: fn(y)[0], (z0,), (v,))[1])


def mode(count=4, k=30):
    """The `count` largest multipliers of the whole map at section k, each with its
    eigenvector's hip x speed entry, and the leading eigenvector by block and by channel."""
    from scipy.sparse.linalg import LinearOperator, eigs
    s = jtu.tree_map(lambda a: a[k], section(k + 1))
    z0, jvp = _jitted_stride_jvp(PARAMS, s)
    operator = LinearOperator((z0.size, z0.size), dtype=np.float64,
                              matvec=lambda v: np.asarray(jvp(jnp.asarray(v.ravel()))))
    values, vectors = eigs(operator, k=count, which="LM", ncv=max(20, 3 * count + 4), tol=1e-7)
    order = np.argsort(-np.abs(values))
    print(f"section {k}: multipliers {np.round(values[order], 4)}")
    for i in order:
        u = np.real(vectors[:, i]) / np.linalg.norm(np.real(vectors[:, i]))
        print(f"  |{abs(values[i]):.3f}|: hip x speed entry {u[8]:+.3f}")
    v = np.real(vectors[:, order[0]]) / np.linalg.norm(np.real(vectors[:, order[0]]))
    from sbbw_jax.constants import COORDINATES, JOINTS, LEGS, MUSCLES
    print("q:", dict(zip(COORDINATES[1:], np.round(v[:8], 3))))
    print("qd:", dict(zip(COORDINATES, np.round(v[8:17], 3))))
    print(f"activation filters {np.linalg.norm(v[17:53]):.3f}, cerebellar filters "
          f"{np.round(v[53:57], 3)}, anchors {np.round(v[57:61], 3)}, previous estimate "
          f"{np.round(v[61:65], 3)}")
    i = floquet.PLANT_SIZE + 8
    joints = [f"{j} {leg}" for leg in LEGS for j in JOINTS]
    channels = {"sensory": joints + ["trunk pitch", "tactile right", "tactile left"],
                "cortical": ["COM right", "pitch right", "COM left", "pitch left"],
                "motor": [f"{m} {leg}" for leg in LEGS for m in MUSCLES]}
    for name, line in (("sensory", s.sensory), ("cortical", s.cortical), ("motor", s.motor)):
        taps = np.linalg.norm(v[i:i + line.buffer.size].reshape(line.buffer.shape), axis=0)
        print(f"{name} taps {np.linalg.norm(taps):.3f}:",
              {c: round(float(x), 3) for c, x in zip(channels[name], taps) if x > 0.01})
        i += line.buffer.size
    print("qd at the section:", dict(zip(COORDINATES, np.round(np.asarray(s.plant.qd), 2))))


def _scaled(name: str, factor: float, params=PARAMS):
    """`params` with one value scaled: gk1 / gk2 and gb1 / gb2 (the cerebellar loops' gains and
    rate gains), ia1 / f2_1 (the COM channel's I_a and F2), xref (x_com_ref), b_hip / b_all
    (b_pass of the hip muscles / of all muscles)."""
    hip = jnp.asarray(params.muscles.moment_arms[2] != 0)
    where = {"gk1": (lambda p: p.cerebellum.gk, jnp.asarray([True, False])),
             "gk2": (lambda p: p.cerebellum.gk, jnp.asarray([False, True])),
             "gb1": (lambda p: p.cerebellum.gb, jnp.asarray([True, False])),
             "gb2": (lambda p: p.cerebellum.gb, jnp.asarray([False, True])),
             "ia1": (lambda p: p.cerebellum.i_a, jnp.asarray([True, False])),
             "f2_1": (lambda p: p.cerebellum.f2, jnp.asarray([True, False])),
             "xref": (lambda p: p.cerebellum.reference, jnp.asarray([True, False])),
             "b_hip": (lambda p: p.muscles.b_pass, hip),
             "b_all": (lambda p: p.muscles.b_pass, jnp.ones(9, bool))}
    path, mask = where[name]
    return eqx.tree_at(path, params, path(params) * jnp.where(mask, factor, 1.0))


def _report(variants: dict, sections=(20, 30)):
    """Largest multipliers at each of `sections` and the speed between the first and last
    section of each variant (label -> params), its gait left to settle from the walking
    start (one vmapped batch of sections)."""
    batch = jtu.tree_map(lambda *x: jnp.stack(x), *variants.values())
    states = floquet._sections(batch, N, max(sections) + 1)
    for i, label in enumerate(variants):
        member = jtu.tree_map(lambda a, i=i: a[i], (batch, states))
        if int(member[1].status[-1]) != 0:
            print(f"{label}: falls at {float(member[1].fall_time[-1]):.2f} s")
            continue
        radius = [np.abs(floquet.multipliers(None, *_jitted_stride_jvp(
            member[0], jtu.tree_map(lambda a, k=k: a[k], member[1]))))[:3] for k in sections]
        q = member[1].plant.q
        speed = float(q[sections[-1], 0] - q[sections[0], 0]) / (
            (sections[-1] - sections[0]) * N * float(PARAMS.config.dt))
        print(f"{label}: |multipliers| " + ", ".join(
            f"section {k} {np.round(r, 3)}" for k, r in zip(sections, radius))
            + f"; speed {speed:.3f} m/s", flush=True)


def scan(name: str, factors, base=()):
    """`_report` of the set with `name` scaled by each factor (`_scaled`); `base`: (name,
    factor) pairs applied first, to the nominal too."""
    start = PARAMS
    for other, f in base:
        start = _scaled(other, f, start)
    _report({"nominal" + "".join(f", {o} x{f:g}" for o, f in base): start} | {
        f"{name} x{f:g}": _scaled(name, f, start) for f in factors})


def grid(axes: dict, sections=(30, 40, 50)):
    """`_report` at `sections` over the product of the scalings in `axes` (name -> factors)."""
    import itertools
    variants = {}
    for combo in itertools.product(*axes.values()):
        p = PARAMS
        for name, f in zip(axes, combo):
            p = _scaled(name, f, p)
        variants[", ".join(f"{n} x{f:g}" for n, f in zip(axes, combo))] = p
    _report(variants, sections)


def leading_ritz_values(jvp_fn, size: int, dtype, key, k: int = 4, iterations: int = 8):
    """The `k` largest eigenvalues of the linear map `jvp_fn` ((size,) -> (size,)) by subspace
    iteration, traceable (vmappable, a candidate CMA-ES term): `iterations` products with a
    block of k orthonormalized vectors (random at start), then the Rayleigh-Ritz values of the
    last block, sorted by modulus, complex (k,)."""
    block = jnp.linalg.qr(jax.random.normal(key, (size, k), dtype))[0]
    apply = jax.vmap(jvp_fn, in_axes=1, out_axes=1)

    def iterate(basis, _):
        return jnp.linalg.qr(apply(basis))[0], None
    basis = jax.lax.scan(iterate, block, None, length=iterations - 1)[0]
    ritz = jnp.linalg.eigvals(basis.T @ apply(basis))
    return ritz[jnp.argsort(-jnp.abs(ritz))]


def ritz(k=30):
    """`leading_ritz_values` at section k against ARPACK, with its wall time."""
    import time
    s = jtu.tree_map(lambda a: a[k], section(k + 1))
    z0, jvp = _jitted_stride_jvp(PARAMS, s)
    fn = floquet.stride_map(PARAMS, s, N)
    def tangent(v):
        return jax.jvp(lambda y: fn(y)[0], (z0,), (v,))[1]
    for iterations in (4, 6, 8):
        start = time.time()
        values = jax.jit(lambda key, i=iterations: leading_ritz_values(
            tangent, z0.size, z0.dtype, key, 4, i))(jax.random.PRNGKey(0))
        print(f"{iterations} iterations of 4 vectors: |Ritz values| "
              f"{np.round(np.abs(np.asarray(values)), 4)}, {time.time() - start:.1f} s")
    print(f"ARPACK: {np.round(np.abs(floquet.multipliers(None, z0, jvp)), 4)}")


if __name__ == "__main__":
    {"differences": differences, "residual": residual, "secant": secant, "full": full,
     "surrogate": lambda: surrogate(sys.argv[2]), "kicks": kicks,
     "growth": growth, "mode": lambda: mode(*[int(a) for a in sys.argv[2:3]]),
     "scan": lambda: scan(sys.argv[2], [float(f) for f in sys.argv[3:] if "=" not in f],
                          [(a.split("=")[0], float(a.split("=")[1])) for a in sys.argv[3:]
                           if "=" in a]),
     "ritz": ritz,
     "grid": lambda: grid({a.split("=")[0]: [float(f) for f in a.split("=")[1].split(",")]
                           for a in sys.argv[2:]})}[sys.argv[1]]()
