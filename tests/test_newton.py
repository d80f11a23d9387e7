"""The one Newton solver (bounding.numerics.newton): its early answers and its stall rule."""
import numpy as np
import pytest

from bounding.numerics.newton import solve


def _system(gap=0.0):
    """x^2 = 2 (and, with a gap, x^2 = 2 + gap too: an inconsistent pair whose residual floors at gap / 2)."""
    calls = {"evaluate": 0, "residual": 0}

    def G(x):
        return np.array([x[0] ** 2 - 2, x[0] ** 2 - 2 - gap])

    def evaluate(x):
        calls["evaluate"] += 1
        return G(x), np.array([[2 * x[0]], [2 * x[0]]]), "extra"

    def residual(x):
        calls["residual"] += 1
        return G(x)
    return evaluate, residual, calls


def test_a_root_met_by_the_line_search_residual_comes_without_its_jacobian_when_asked():
    evaluate, residual, calls = _system()
    with_j = solve(evaluate, [1.0], tol=1e-12, residual=residual)
    n_with = calls["evaluate"]
    evaluate, residual, calls = _system()
    root = solve(evaluate, [1.0], tol=1e-12, residual=residual, jacobian_at_root=False)
    assert root.converged and abs(root.x[0] - np.sqrt(2)) < 1e-12 and root.x[0] == with_j.x[0]
    assert root.jacobian is None and root.extra is None and with_j.jacobian is not None
    assert calls["evaluate"] == n_with - 1


def test_a_residual_that_stops_halving_below_the_stall_level_is_a_stall():
    evaluate, _, calls = _system(gap=4e-10)
    sol = solve(evaluate, [1.0], tol=1e-10, stall=1)
    assert not sol.converged and sol.stalled and 1e-10 < sol.residual < 1e-6
    assert calls["evaluate"] <= 8
    evaluate, _, calls = _system(gap=4e-10)
    slow = solve(evaluate, [1.0], tol=1e-10, stall=False, max_iter=20)
    assert not slow.stalled and slow.iterations == 20 and calls["evaluate"] > 20


def test_chord_steps_keep_a_broyden_updated_jacobian_while_the_residual_falls_tenfold_and_meet_the_same_root():
    evaluate, residual, calls = _system()
    newton = solve(evaluate, [1.3], tol=1e-13, residual=residual)
    n_newton = calls["evaluate"]
    evaluate, residual, calls = _system()
    chord = solve(evaluate, [1.3], tol=1e-13, residual=residual, chord_below=0.1)
    assert chord.converged and abs(chord.x[0] - np.sqrt(2)) < 1e-13
    assert calls["evaluate"] == 2 < n_newton  # the start's Jacobian and the root's
    assert chord.iterations <= newton.iterations + 1  # superlinear: the plain chord method takes 12 here
    assert chord.jacobian is not None and chord.jacobian[0, 0] == 2 * chord.x[0]  # the root's, not the one kept
    evaluate, residual, calls = _system()
    root_only = solve(evaluate, [1.3], tol=1e-13, residual=residual, chord_below=0.1, jacobian_at_root=False)
    assert root_only.x[0] == chord.x[0] and root_only.jacobian is None and calls["evaluate"] == 1
    evaluate, residual, calls = _system()
    far = solve(evaluate, [40.0], tol=1e-13, residual=residual, chord_below=0.1)  # slow contraction: Newton
    assert far.converged and calls["evaluate"] >= 5


def test_chord_steps_solve_for_the_free_unknowns_only_and_say_when_the_kept_jacobian_is_not_the_last_iterates():
    def evaluate(x):  # x[1] enters G, but it is held fixed
        G = np.array([x[0] ** 2 - 2 * x[1], x[0] ** 2 - 2 * x[1]])
        return G, np.array([[2 * x[0], -2.0], [2 * x[0], -2.0]]), None

    sol = solve(evaluate, [1.3, 1.0], tol=1e-13, free=[0], residual=lambda x: evaluate(x)[0], chord_below=0.25)
    assert sol.converged and sol.x[1] == 1.0 and abs(sol.x[0] - np.sqrt(2)) < 1e-13
    short = solve(evaluate, [1.3, 1.0], tol=1e-13, free=[0], residual=lambda x: evaluate(x)[0], chord_below=0.25,
                  max_iter=2)
    assert not short.converged and short.jacobian is None and short.extra is None  # ended on a chord step
    with pytest.raises(ValueError, match="chord_below must be in"):
        solve(evaluate, [1.3, 1.0], tol=1e-13, residual=lambda x: evaluate(x)[0], chord_below=1.0)


@pytest.mark.parametrize("damped", [True, False])
def test_the_time_budget_holds_between_the_trials_of_one_step(damped):
    """A step whose trials all fail (the residual only rises away from a minimum of x^2 + 1): Levenberg-Marquardt
    tries up to 30 damping levels, the line search up to 14 halvings, each an evaluation of 20 ms; a budget of
    70 ms ends the solve within a few of them, not after all of a step's."""
    import time

    from bounding.numerics.budget import BudgetExceeded, time_limit
    calls = {"n": 0}

    def G(x):
        calls["n"] += 1
        time.sleep(0.02)
        return np.array([x[0] ** 2 + 1.0])

    def evaluate(x):  # a wrong Jacobian, so that no trial along its step lowers the residual
        return G(x), np.array([[-1.0]]), None
    t0 = time.perf_counter()
    with pytest.raises(BudgetExceeded), time_limit(0.07):
        solve(evaluate, [1.0], tol=1e-12, residual=G, damped=damped, max_iter=1)
    assert time.perf_counter() - t0 < 1.0 and calls["n"] <= 6
