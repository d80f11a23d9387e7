"""Sensitivities and well-posedness of a solved gait (bounding.numerics.sensitivity on the gait's shooting)."""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from bounding.gait.model import NQUAD
from bounding.gait.model import model as model_of
from bounding.gait.segments import full_shooting, kt_direction, shooting_sensitivity
from bounding.gait.shooting import extra_rows, posedness_rows, well_posed
from bounding.numerics.hybrid import compose
from bounding.parameters import GAIT_INDEX, INDEX
from bounding.numerics.buffered import buffered
from bounding.numerics.sensitivity import implicit_derivatives, return_map_jacobian

GAIT_SENSITIVITY_PARAMETERS = ("k_t", "k_leg", "m", "J", "L")
IMPULSE_NAMES = ("hind_horizontal", "hind_vertical", "fore_horizontal", "fore_vertical", "hind_magnitude",
                 "fore_magnitude")


@functools.lru_cache(maxsize=None)
def grf_at(kind: str, segments: tuple, steps: int, k: int, leg: int, asymmetric: bool = False, vertical=False):
    """|F_leg| (vertical: its vertical component F_leg,y) at the fraction `frac` of segment k of the cycle from
    the apex, and its Jacobians in w, p and cond = [E0, xdot_c(0), thetadot1(0)]."""
    mdl = model_of(kind, asymmetric)
    w, frac, cond, p = (ca.MX.sym("w", 3 + len(segments) + mdl.n_rest), ca.MX.sym("frac"), ca.MX.sym("cond", 3),
                        ca.MX.sym("p", mdl.np))
    x0 = mdl.apex_of(w, len(segments), cond, p)
    X = compose(mdl, segments[:k], ca.vertcat(x0, ca.MX.zeros(2 + NQUAD)), w[3:3 + k], p, w[1:3], steps, [])
    X = mdl.flow(segments[k].mode, X, frac * w[3 + k], p, steps)
    F = mdl.grf(X, p, ca.DM(segments[k].mode))
    mag = F[2 * leg + 1] if vertical else ca.norm_2(F[2 * leg:2 * leg + 2])
    J = ca.jacobian(mag, ca.vertcat(w, p, cond))  # one sweep for the three blocks: 14 ms against 35 ms
    n_w, n_p = w.shape[0], p.shape[0]
    return ca.Function("grf_at", [w, frac, cond, p], [mag, J[:, :n_w], J[:, n_w:n_w + n_p], J[:, n_w + n_p:]],
                       ["w", "frac", "cond", "p"], ["F", "F_w", "F_p", "F_cond"])


def _directions(gait, extra) -> tuple[list, np.ndarray]:
    """(names, D): the directions in p of GAIT_SENSITIVITY_PARAMETERS (both sides at once in the asymmetric
    model: d/dm = d/dm1 + d/dm2) and of `extra` (name: vector in p), as the columns of D."""
    n_p = gait.dynamics.np
    cols = []
    for name in GAIT_SENSITIVITY_PARAMETERS:
        d = np.zeros(n_p)
        for key in ((name,) if not gait.asymmetric or name == "k_t" else (name + "1", name + "2")):
            d[(GAIT_INDEX if gait.asymmetric else INDEX)[key]] = 1.0
        cols.append(d)
    extra = dict(extra or {})
    return list(GAIT_SENSITIVITY_PARAMETERS) + list(extra), np.array(cols + [np.asarray(v, float) for v in extra.values()]).T


def gait_sensitivities(gait, directions: dict | None = None) -> dict:
    """d(period, impulses, peak GRF)/d(k_t, k_leg, m, J, L) at fixed E0, xdot_c(0), thetadot1(0), and d/dE0 at
    fixed parameters, speed and pitch rate, by the implicit function theorem on the shooting system with its
    well-posedness rows (which do not depend on p); also along each of `directions` (name: a vector in the
    gait's p, e.g. a mass split). The
    impulses are quadratures carried by the flow, I(w, p); the peak GRF moves with w and p at its located
    time (at the peak d|F|/dt = 0: the envelope theorem), and so does the peak vertical GRF at its own."""
    if not gait.found or not gait.peaks:
        raise ValueError(f"no sensitivities of a gait that was not found and measured ({gait.message})")
    sens = shooting_sensitivity(gait.model, tuple(gait.segments), gait.steps, gait.asymmetric)
    cond, p = np.array([gait.E0, gait.xdot, gait.thetadot]), gait.p
    Gw, Gp, _, Iw, Ip, Gc, Ic = (np.array(v) for v in sens(gait.w, cond, p))
    rows = extra_rows(gait)
    names, D = _directions(gait, directions)
    names = names + ["E0"]  # the last column: along cond's E0 (p fixed)
    Gw, Gd = np.vstack([Gw, rows]), np.vstack([np.column_stack([Gp @ D, Gc[:, 0]]),
                                               np.zeros((len(rows), D.shape[1] + 1))])
    n_w, K = len(gait.w), len(gait.segments)
    dT = implicit_derivatives(Gw, Gd, np.r_[np.zeros(3), np.ones(K), np.zeros(n_w - 3 - K)][None, :],
                              np.zeros((1, len(names))))
    dI = implicit_derivatives(Gw, Gd, Iw, np.column_stack([Ip @ D, Ic[:, 0]]))
    out = {"period": dict(zip(names, map(float, dT[0])))}
    for k, name in enumerate(IMPULSE_NAMES):
        out[f"impulse_{name}"] = dict(zip(names, map(float, dI[k])))
    for leg, (name, (_, k, frac)) in enumerate(zip(("hind", "fore"), gait.peaks)):
        fn = grf_at(gait.model, tuple(gait.segments), gait.steps, k, leg, gait.asymmetric)
        _, Fw, Fp, Fc = (np.array(v) for v in fn(gait.w, frac, cond, p))
        dF = implicit_derivatives(Gw, Gd, Fw, np.c_[Fp @ D, Fc[:, :1]])
        out[f"peak_grf_{name}"] = dict(zip(names, map(float, dF[0])))
    for leg, (name, (_, k, frac)) in enumerate(zip(("hind", "fore"), gait.vertical_peaks)):
        fn = grf_at(gait.model, tuple(gait.segments), gait.steps, k, leg, gait.asymmetric, vertical=True)
        _, Fw, Fp, Fc = (np.array(v) for v in fn(gait.w, frac, cond, p))
        dF = implicit_derivatives(Gw, Gd, Fw, np.c_[Fp @ D, Fc[:, :1]])
        out[f"peak_grf_vertical_{name}"] = dict(zip(names, map(float, dF[0])))
    return out


FLOQUET_STEP = 1e-6  # relative: the central difference of DP along the implicit function theorem's tangent


def floquet_sensitivities(gait, parameters=("k_t", "k_leg"),
                          directions: dict | None = None) -> tuple[np.ndarray, dict]:
    """(|lambda_i|, {name: d|lambda_i|/d name}) of the nontrivial Floquet multipliers of the apex return map
    at fixed touchdown angles (those of gait.floquet_nontrivial, in their order), at fixed E0, xdot_c(0),
    thetadot1(0) (and along E0, "E0" among `parameters`, at fixed p; its column of G by central differences of
    the shooting's residual; and along `directions`, name: a vector in the gait's p, as in gait_sensitivities).
    The tangent (dw, dp) of the gait along each parameter comes from the implicit function theorem on the
    shooting system; a simple multiplier moves by u^H dDP v / u^H v (v, u its right and left
    eigenvectors) and its modulus by Re(conj(lambda) dlambda) / |lambda|. dDP, the derivative of the return
    map's Jacobian along the tangent, is a central difference of the shooting's Poincare blocks at
    w +- h dw, p +- h dp (h = FLOQUET_STEP of the parameter; no gait is re-solved): their own derivative by
    AD, on CasADi's virtual machine, took 2.9 s a direction against 20 ms."""
    if not gait.found or not gait.floquet_nontrivial.size:
        raise ValueError(f"no Floquet sensitivities of a gait that was not found and measured ({gait.message})")
    names, D = _directions(gait, directions)
    newton, poincare, residual = (buffered(f) for f in full_shooting(gait.model, tuple(gait.segments), gait.steps,
                                                                     gait.asymmetric))
    cond, p, K = np.array([gait.E0, gait.xdot, gait.thetadot]), np.asarray(gait.p, float), len(gait.segments)
    mdl = gait.dynamics

    def DP(w, p, c):
        x0 = np.array(mdl.apex_of(w, K, c, p)).ravel()
        return return_map_jacobian(*poincare(x0, w[1:3], w[3:3 + K], p))

    lam, V = np.linalg.eig(DP(np.asarray(gait.w, float), p, cond))
    idx = [int(np.argmin(np.abs(lam - m))) for m in gait.floquet_nontrivial]
    if not parameters:  # the moduli alone
        return np.abs(lam[idx]), {}
    dirs, columns = [], []  # per parameter: (dp, dcond, h) and G's derivative along it
    Gw = None
    for name in parameters:
        if name == "E0":  # along cond's E0: G's column by central differences of the shooting's residual
            dp, dc, h = np.zeros_like(p), np.eye(3)[0], FLOQUET_STEP * max(1.0, gait.E0)
            columns.append((residual(gait.w, cond + h * dc, p)[0] - residual(gait.w, cond - h * dc, p)[0]) / (2 * h))
        else:
            dp, dc = D[:, names.index(name)], np.zeros(3)
            h = FLOQUET_STEP * max(1.0, float(np.max(np.abs(p[dp != 0]))))
            _, Gw, Gd, _ = newton(gait.w, cond, p, dp)  # G_w and G_p . d, compiled
            columns.append(Gd)
        dirs.append((dp, dc, h))
    if Gw is None:
        Gw = newton(gait.w, cond, p, np.zeros_like(p))[1]
    rows = extra_rows(gait)
    dw = -np.linalg.lstsq(np.vstack([Gw, rows]), np.vstack([np.column_stack(columns),
                                                           np.zeros((len(rows), len(columns)))]), rcond=None)[0]
    U = np.linalg.inv(V)  # rows: the left eigenvectors, scaled so that U V = I
    out = {}
    for j, (name, (dp, dc, h)) in enumerate(zip(parameters, dirs)):
        dDP = (DP(gait.w + h * dw[:, j], p + h * dp, cond + h * dc)
               - DP(gait.w - h * dw[:, j], p - h * dp, cond - h * dc)) / (2 * h)
        dlam = np.einsum("ij,jk,ki->i", U[idx], dDP, V[:, idx])
        out[name] = (np.conj(lam[idx]) * dlam).real / np.abs(lam[idx])
    return np.abs(lam[idx]), out


def rank_report(gait) -> dict:
    """Unknowns, conditions and the numerical rank of the shooting Jacobian without gamma1 = gamma2.

    family_dimension = unknowns - rank: 1 for hopping (the family the extra condition cuts), 0 for
    bounding (isolated gaits)."""
    rows = posedness_rows(len(gait.w), False, gait.model == "rigid", gait.asymmetric)
    fn = well_posed(full_shooting(gait.model, tuple(gait.segments), gait.steps, gait.asymmetric)[0], rows,
                    kt_direction(gait.dynamics))
    _, Gw, _ = fn(gait.w, np.array([gait.E0, gait.xdot, gait.thetadot]), gait.p)
    sv = np.linalg.svd(np.array(Gw), compute_uv=False)
    rank = int(np.sum(sv > 1e-8 * sv[0]))
    return {"unknowns": len(gait.w), "conditions": int(np.array(Gw).shape[0]), "rank": rank,
            "singular_values": sv.tolist(), "family_dimension": len(gait.w) - rank}
