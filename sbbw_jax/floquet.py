"""Orbital stability: Floquet multipliers of the stride map, from forward-mode products.

Section. The pattern generator is a clock (phase = phase0 + f_PG t), so the Poincare section
"phase crossing" is the fixed time grid t_k = k T, T = 1 / f_PG (rounded to whole steps of dt;
the phase then misses the section by < dt f_PG cycles). The stride map P sends the section
vector z at t_k to z at t_{k+1}. z is everything in `ModelState` that evolves and is neither a
clock nor a label (`section_vector`, about 6300 numbers at dt 0.5 ms):
- the plant: q without the hip's x, qd, muscle activation filters, cerebellar filters (57,
  `plant_vector`);
- the contact anchors relative to the hip's x (4) and the cerebellar input one step ago (4);
- the three delay lines' taps, newest first (n_taps x 31): the delayed feedback's history,
  without which a delayed loop's effect on a perturbation is cut off at the section.
Held, not coordinates: t and the phase (the section coordinate, multiplier 1), the hip's x (on
flat ground the dynamics are invariant to it: neutral multiplier 1), the stick/slip flags (0/1,
decided once per step), the ring buffers' heads and the status.

The multipliers are the eigenvalues of dP/dz of largest modulus (stable orbit: all |lambda| <
1), by ARPACK's implicitly restarted Arnoldi method (`scipy.sparse.linalg.eigs`, SciPy being a
dependency of JAX) on `jax.jvp` products, about 40 strides of tangent each; a map of at most
`DENSE_MAX` coordinates gets its full Jacobian by `jax.jacfwd`. In hard mode the fixed-step map
is smooth near the orbit (a threshold that switches at a step keeps switching at that step
under a small enough perturbation), so these are the discrete map's multipliers; what a larger
perturbation does by moving a switch by whole steps is not in them
(docs/notes/2026-12-12-floquet.md).

The tangent loops are compiled as one function (the einsums' tangents are products and sums,
`_numerics.einsum`: a stride's JVP at 1.9x the forward stride). `tangent_growth` carries one
tangent along the walk itself instead of around a section: the largest Lyapunov multiplier a
stride, cheap and traceable enough for a search's cost.

When a rollout falls before completing a stride there is no periodic orbit: `model_floquet`
then returns the finite-time Jacobian of the map from t = 0 over 90 % of the time to the fall,
flagged `valid=False` (its spectral radius measures how perturbations grow before the fall; it
is not a Floquet multiplier).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from scipy.sparse.linalg import ArpackError, LinearOperator, eigs

from .constants import STATUS_INVALID, STATUS_OK
from .delays import DelayLine
from .dynamics import ContinuousState
from .params import ModelParams
from .state import ModelState, initial_state
from .step import step
from .validate import mark_invalid

PLANT_SIZE = 57  # q[1:] (8), qd (9), activation filters (36), cerebellar filters (4)
DENSE_MAX = 64  # maps with at most this many coordinates: dense Jacobian
N_MULTIPLIERS = 6  # how many of the largest multipliers the Arnoldi method finds


def multipliers(map_fn, x0, jvp_fn=None, k: int = N_MULTIPLIERS) -> np.ndarray:
    """Eigenvalues of d map_fn / dx at `x0`, sorted by modulus, largest first (host).

    All of them from `jax.jacfwd` for at most `DENSE_MAX` coordinates; else the `k` largest by
    ARPACK on Jacobian-vector products (`jvp_fn(v)` if given, e.g. a jitted one, else
    `jax.jvp(map_fn, (x0,), (v,))`).
    """
    x0 = jnp.asarray(x0)
    size = x0.shape[0]
    if size <= DENSE_MAX:
        return sort_eigenvalues(np.linalg.eigvals(np.asarray(jax.jacfwd(map_fn)(x0))))
    if jvp_fn is None:
        def jvp_fn(v):
            return jax.jvp(map_fn, (x0,), (v,))[1]

    def matvec(v):
        return np.asarray(jvp_fn(jnp.asarray(v.ravel(), x0.dtype)), np.float64)

    operator = LinearOperator((size, size), matvec=matvec, dtype=np.float64)
    tol = 1e-8 if x0.dtype == jnp.float64 else 1e-4
    values = eigs(operator, k=k, which="LM", ncv=max(4 * k, 20), tol=tol,
                  return_eigenvectors=False)
    return sort_eigenvalues(values)


def sort_eigenvalues(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values)
    return values[np.argsort(-np.abs(values), kind="stable")]


def plant_vector(plant: ContinuousState):
    """x = (q[1:], qd, activation, cerebellum) flattened (57,): all but the hip's x."""
    return jnp.concatenate([plant.q[1:], plant.qd, plant.activation.ravel(),
                            plant.cerebellum.ravel()])


def plant_from_vector(plant: ContinuousState, x) -> ContinuousState:
    """`plant` with (q[1:], qd, activation, cerebellum) replaced from `x` (hip x and phase
    kept)."""
    q = jnp.concatenate([plant.q[:1], x[:8]])
    return ContinuousState(q=q, qd=x[8:17], activation=x[17:53].reshape(2, 2, 9),
                           cerebellum=x[53:57].reshape(2, 2), phase=plant.phase)


def _ages(line: DelayLine):
    """Ring-buffer row of each tap, newest first."""
    n_taps = line.buffer.shape[0]
    return (line.head - jnp.arange(n_taps)) % n_taps


def section_vector(state: ModelState):
    """z (module docstring): plant (57), anchors - hip x (4), previous cerebellar input (4),
    the sensory, cortical and motor taps newest first; shape (65 + n_taps * 31,)."""
    lines = (state.sensory, state.cortical, state.motor)
    return jnp.concatenate([plant_vector(state.plant), state.contact.anchor - state.plant.q[0],
                            state.previous_estimate.ravel()]
                           + [line.buffer[_ages(line)].ravel() for line in lines])


def state_from_section(state: ModelState, z) -> ModelState:
    """`state` with its section vector replaced by `z` (the held parts kept)."""
    plant = plant_from_vector(state.plant, z[:PLANT_SIZE])
    anchor = z[PLANT_SIZE:PLANT_SIZE + 4] + state.plant.q[0]
    previous = z[PLANT_SIZE + 4:PLANT_SIZE + 8].reshape(2, 2)
    lines, i = [], PLANT_SIZE + 8
    for line in (state.sensory, state.cortical, state.motor):
        taps = z[i:i + line.buffer.size].reshape(line.buffer.shape)
        lines.append(DelayLine(jnp.zeros_like(line.buffer).at[_ages(line)].set(taps), line.head))
        i += line.buffer.size
    return eqx.tree_at(lambda s: (s.plant, s.contact.anchor, s.previous_estimate, s.sensory,
                                  s.cortical, s.motor), state, (plant, anchor, previous, *lines))


def advance(params: ModelParams, state: ModelState, n_steps: int, horizon=None) -> ModelState:
    """`state` after `n_steps` steps (no drive); steps from `horizon` on (traced) are skipped."""
    def body(s, i):
        new, _ = step(params, s)
        if horizon is not None:
            new = jtu.tree_map(lambda a, b: jnp.where(i < horizon, a, b), new, s)
        return new, None
    return jax.lax.scan(body, state, jnp.arange(n_steps))[0]


def stride_map(params: ModelParams, state: ModelState, n_steps: int, horizon=None):
    """P(z): the section vector after `n_steps` (or `horizon`) steps from `state` with its
    section vector replaced by z; returns (z', status)."""
    def fn(z):
        s = advance(params, state_from_section(state, z), n_steps, horizon)
        return section_vector(s), s.status
    return fn


def stride_steps(params: ModelParams) -> int:
    return int(round(1.0 / (float(params.pattern.frequency) * params.config.dt)))


@eqx.filter_jit
def _sections(params: ModelParams, n: int, strides: int):
    """States at t = k n dt, k = 0..strides, of the walking start (vmapped over params)."""
    def one(p):
        s0 = mark_invalid(p, initial_state(p, "walking"))

        def body(s, _):
            s2 = advance(p, s, n)
            return s2, s2
        states = jax.lax.scan(body, s0, None, length=strides)[1]
        return jtu.tree_map(lambda a, b: jnp.concatenate([a[None], b]), s0, states)
    return jax.vmap(one)(params)


@eqx.filter_jit
def _stride_jvp(params: ModelParams, state: ModelState, n: int, horizon, v):
    """dP/dz v at `state`'s section vector (one member)."""
    return jax.jvp(lambda z: stride_map(params, state, n, horizon)(z)[0],
                   (section_vector(state),), (v,))[1]


def _member_multipliers(params: ModelParams, state: ModelState, n: int, horizon):
    """The largest `N_MULTIPLIERS` multipliers, or NaNs if the tangent is not finite."""
    def jvp_fn(v):
        dz = _stride_jvp(params, state, n, horizon, v)
        if not np.all(np.isfinite(np.asarray(dz))):
            raise FloatingPointError("non-finite tangent")
        return dz
    try:
        return multipliers(None, section_vector(state), jvp_fn)
    except (FloatingPointError, ArpackError):
        return np.full(N_MULTIPLIERS, np.nan)


def model_floquet(params: ModelParams, strides: int = 4) -> list[dict]:
    """Floquet analysis of a batch of parameter sets (leading axis; one set: add it with
    `jax.tree.map(lambda x: x[None], params)`), all with the same f_PG and dt.

    Walks `strides` strides from the walking start (one vmapped rollout), takes the last
    complete stride before any fall as the map's start section (the last one, k = strides - 1,
    if it does not fall), and finds each member's largest multipliers of the full stride map
    (module docstring; one compiled tangent rollout for all members). Per member: `valid` (a
    complete stride without falling), `section_time_s`, `horizon_s`, `multipliers` ([re, im]
    of the `N_MULTIPLIERS` largest), `spectral_radius`, `stable` (radius < 1, valid only),
    `residual` |P(x) - x| / |x| of the plant vector x at the section (small on a periodic
    orbit), `section_residual` the same of the whole section vector (delay-line taps too),
    `fall_time_s`, `note` (members with invalid parameters: `valid` False and a note saying
    so).
    """
    freq = np.asarray(params.pattern.frequency).ravel()
    if not np.allclose(freq, freq[0]):
        raise ValueError("model_floquet needs one f_PG for the whole batch")
    dt = params.config.dt
    n = int(round(1.0 / (float(freq[0]) * dt)))
    states = _sections(params, n, strides)
    fall = np.asarray(states.fall_time)[:, -1]
    size = fall.shape[0]
    period = n * dt
    ks, horizons, valid = [], [], []
    for i in range(size):
        if fall[i] < 0:
            ks.append(strides - 1), horizons.append(n), valid.append(True)
            continue
        complete = int(np.floor(fall[i] / period + 1e-9))
        if complete >= 1:
            ks.append(min(complete, strides) - 1), horizons.append(n), valid.append(True)
        else:
            ks.append(0), horizons.append(max(1, int(0.9 * fall[i] / dt))), valid.append(False)
    ks = np.asarray(ks)
    start = jtu.tree_map(lambda a: a[np.arange(size), ks], states)
    after = jtu.tree_map(lambda a: a[np.arange(size), np.minimum(ks + 1, strides)], states)
    status = np.asarray(after.status)  # the trajectory's own stride from the section
    lams = [np.full(N_MULTIPLIERS, np.nan) if status[i] == STATUS_INVALID else
            _member_multipliers(*jtu.tree_map(lambda a, i=i: a[i], (params, start)), n,
                                jnp.asarray(horizons[i])) for i in range(size)]
    z0 = np.asarray(jax.vmap(section_vector)(start))
    z1 = np.asarray(jax.vmap(section_vector)(after))
    out = []
    for i in range(size):
        ok = bool(valid[i] and status[i] == STATUS_OK)
        lam = lams[i]
        radius = float(np.abs(lam[0]))
        residual, section_residual = (
            float(np.linalg.norm(b - a) / max(np.linalg.norm(a), 1e-12))
            for a, b in ((z0[i, :PLANT_SIZE], z1[i, :PLANT_SIZE]), (z0[i], z1[i])))
        if status[i] == STATUS_INVALID:
            note = "invalid parameters (a rule of validate.params_valid fails): not run"
        elif ok:
            note = (f"stride map from t = {ks[i] * period:.2f} s"
                    + ("" if residual < 0.1 else
                       f"; not yet periodic (residual {residual:.2f}), multipliers of a "
                       f"transient stride"))
        else:
            note = (f"no complete stride before the fall at {fall[i]:.2f} s: no periodic "
                    f"orbit; finite-time Jacobian over {horizons[i] * dt:.2f} s")
        out.append({
            "valid": ok, "section_time_s": float(ks[i] * period),
            "horizon_s": float(horizons[i] * dt), "period_s": float(period),
            "multipliers": [[float(v.real), float(v.imag)] for v in lam],
            "spectral_radius": radius, "stable": bool(ok and radius < 1),
            "residual": residual if ok else None,
            "section_residual": section_residual if ok else None,
            "fall_time_s": None if fall[i] < 0 else float(fall[i]), "note": note,
        })
    return out


@eqx.filter_jit
def _kicked_sections(params: ModelParams, state: ModelState, n: int, strides: int, z_starts):
    """Section vectors after each of `strides` strides from `state` with its section vector
    replaced by each row of `z_starts` (kicks, strides, size), and each end status (kicks,)."""
    def one(z):
        def body(s, _):
            s2 = advance(params, s, n)
            return s2, section_vector(s2)
        end, zs = jax.lax.scan(body, state_from_section(state, z), None, length=strides)
        return zs, end.status
    return jax.vmap(one)(z_starts)


def orbit_response(params: ModelParams, section: int = 12, strides: int = 12,
                   amplitudes=(1e-3, 3e-3, 1e-2, 3e-2), directions: int = 4,
                   seed: int = 0) -> dict:
    """How one set's walk answers kicks of its plant state: nonlinear, beyond the multipliers.

    From the walking start's section `section` (t = section T), the plant vector x is moved by
    a |x| d for each amplitude a and `directions` random unit directions d (in plant
    coordinates), and every kicked copy is walked `strides` strides with the unkicked one, in
    one vmapped batch. Returns (host arrays): `deviation` (amplitudes, directions, strides),
    |x_k - x_k^0| / |x_k^0| of the plant vector against the unkicked walk at each section;
    `fell` (amplitudes, directions); `jitter` (strides,), the unkicked walk's own
    stride-to-stride plant residual (a kicked walk back on the attractor deviates by about
    that much); `section_time_s`.
    """
    n = stride_steps(params)
    start = jtu.tree_map(lambda a: a[0, -1],
                         _sections(jtu.tree_map(lambda a: a[None], params), n, section))
    z0 = np.asarray(section_vector(start))
    x0 = z0[:PLANT_SIZE]
    d = np.random.default_rng(seed).normal(size=(len(amplitudes), directions, PLANT_SIZE))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    kicks = np.zeros((len(amplitudes), directions, z0.shape[0]))
    kicks[..., :PLANT_SIZE] = np.asarray(amplitudes)[:, None, None] * np.linalg.norm(x0) * d
    starts = np.concatenate([z0[None], (z0 + kicks).reshape(-1, z0.shape[0])])
    zs, status = _kicked_sections(params, start, n, strides, jnp.asarray(starts, z0.dtype))
    x = np.asarray(zs)[..., :PLANT_SIZE]
    nominal, kicked = x[0], x[1:].reshape(len(amplitudes), directions, strides, PLANT_SIZE)
    deviation = (np.linalg.norm(kicked - nominal, axis=-1)
                 / np.linalg.norm(nominal, axis=-1))
    track = np.concatenate([x0[None], nominal])
    jitter = np.linalg.norm(np.diff(track, axis=0), axis=-1) / np.linalg.norm(track[:-1], axis=-1)
    return {"amplitudes": np.asarray(amplitudes), "deviation": deviation,
            "fell": np.asarray(status)[1:].reshape(len(amplitudes), directions) != STATUS_OK,
            "jitter": jitter,
            "section_time_s": section * n * params.config.dt}


def tangent_growth(params: ModelParams, n_steps: int, start: int = 10, strides: int = 24,
                   discard: int = 4, seed: int = 0):
    """The walk's tangent growth a stride: its largest Lyapunov multiplier, traceable.

    From section `start` of the walking start (t = start T), a random unit tangent of the whole
    section vector is carried `strides` strides by `jax.jvp` along the walk itself, rescaled to
    unit length after each stride; returns (exp of the mean log growth over the strides after
    the first `discard`, which turn it towards the leading direction; the end `status`). On a
    periodic orbit this tends to the largest |Floquet multiplier|; on a near-periodic
    attractor (the session 5-12 set's), whose one-stride multipliers wander with the section,
    it averages them (float64 and float32 within 0.03 of each other on four sets of session
    7's gk_COM / F2 scan, docs/notes/2026-12-12-floquet.md, session 9). Below 1:
    infinitesimally close walks converge (a switch that moves by a step is not in it). `n_steps`
    (static) is `stride_steps(params)`; costs `start` strides and `strides` tangent strides,
    whose loops are compiled as one function (`_numerics.einsum`); run a population
    through `jax.lax.map`, not `vmap` (a vmapped tangent loop is not, and ran 4x slower).
    """
    state = advance(params, mark_invalid(params, initial_state(params, "walking")),
                    start * n_steps)

    def walk(s, z):
        s2 = advance(params, state_from_section(s, z), n_steps)
        return section_vector(s2), s2
    z = section_vector(state)
    v = jax.random.normal(jax.random.PRNGKey(seed), z.shape, z.dtype)
    growth, end = mean_growth(walk, state, z, v, strides, discard)
    return growth, end.status


def section_radii(params: ModelParams, n_steps: int, sections=(12, 20, 30, 40),
                  krylov: int = 10, seed: int = 0):
    """The stride map's largest |multiplier| at each of `sections` (increasing; t = k T) of
    the walking start, traceable: the largest |Ritz value| of `krylov` Arnoldi steps
    (`leading_ritz_radius`) on the section's stride JVP, i.e. `krylov` tangent strides a
    section (ARPACK in `model_floquet` takes about 40). `n_steps` (static) is
    `stride_steps(params)`. Returns (radii (len(sections),), the last section's status); run a
    population through `jax.lax.map` (`tangent_growth`'s note)."""
    state = mark_invalid(params, initial_state(params, "walking"))
    key, radii, done = jax.random.PRNGKey(seed), [], 0
    for k in sections:
        state, done = advance(params, state, (k - done) * n_steps), k
        z = section_vector(state)
        v = jax.random.normal(jax.random.fold_in(key, k), z.shape, z.dtype)
        radii.append(leading_ritz_radius(
            lambda w, state=state: _stride_jvp(params, state, n_steps, None, w), v, krylov))
    return jnp.stack(radii), state.status


def leading_ritz_radius(tangent, v, steps: int):
    """The largest |eigenvalue| of the Hessenberg matrix of `steps` Arnoldi steps on the linear
    map `tangent` ((n,) -> (n,)) from `v` (n,), Gram-Schmidt applied twice a step; traceable.
    Exact once the Krylov space is invariant (steps >= n), an estimate of the spectral radius
    below that, good when the leading multipliers are separated from the bulk."""
    rows = jnp.arange(steps + 1)
    basis = jnp.zeros((steps + 1, v.shape[0]), v.dtype).at[0].set(v / jnp.linalg.norm(v))
    hessenberg = jnp.zeros((steps + 1, steps), v.dtype)

    def arnoldi_step(j, carry):
        basis, hessenberg = carry
        w, h = tangent(basis[j]), jnp.zeros(steps + 1, v.dtype)
        for _ in range(2):
            c = jnp.where(rows <= j, basis @ w, 0.0)
            w, h = w - c @ basis, h + c
        norm = jnp.linalg.norm(w)
        hessenberg = hessenberg.at[:, j].set(h.at[j + 1].set(norm))
        return basis.at[j + 1].set(w / jnp.maximum(norm, jnp.finfo(v.dtype).tiny)), hessenberg

    _, hessenberg = jax.lax.fori_loop(0, steps, arnoldi_step, (basis, hessenberg))
    return jnp.max(jnp.abs(jnp.linalg.eigvals(hessenberg[:steps])))


def mean_growth(walk, carry, z, v, strides: int, discard: int):
    """Power iteration along a trajectory: `walk(carry, z) -> (z', carry')` is one stride from
    section vector z (carry: what else the stride needs, taken from its own end); the tangent
    v is carried `strides` strides by `jax.jvp` and rescaled to unit length after each.
    Returns (exp of the mean log growth after the first `discard` strides, the final carry).
    For a linear map z -> A z this tends to A's spectral radius."""
    def body(state, _):
        carry, z, v = state
        z2, dz, carry2 = jax.jvp(lambda y: walk(carry, y), (z,), (v,), has_aux=True)
        norm = jnp.linalg.norm(dz)
        return (carry2, z2, dz / norm), jnp.log(norm)

    (end, _, _), logs = jax.lax.scan(body, (carry, z, v / jnp.linalg.norm(v)), None,
                                     length=strides)
    return jnp.exp(jnp.mean(logs[discard:])), end
