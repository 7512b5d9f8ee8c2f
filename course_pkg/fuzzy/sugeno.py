"""Section III.A: the intelligent controller, a zero-order Sugeno fuzzy system with 25 rules.

Inputs: the displacement error e (m) and its rate de (m/s), each with five fuzzy sets NB, NS, ZE,
PS, PB (Figs. 3-4; the figures are missing, so ours are the usual ones: evenly spaced triangles
with shoulders at both ends, scaled by ``e_range`` and ``de_range``). Output: the motor voltage V,
five singletons (Fig. 5). Table II gives the rule for every pair:

    rule (i, j): if e is E_i and de is D_j then V = z_{T[j][i]}.

Zero-order Sugeno inference: each rule fires with strength w_ij = t(μ_Ei(e), μ_Dj(de)) (``t`` the
product or the minimum), and

    V = Σ_ij w_ij z_ij / Σ_ij w_ij.

With triangles that sum to one and the product, this is bilinear interpolation of Table II between
the set centres: a smooth, saturating, nonlinear PD law (:func:`control_surface` shows it).
Everything is vectorised over any number of (e, de) pairs.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float_array, positive

#: The five linguistic terms, in order (index 0..4).
TERMS = ("NB", "NS", "ZE", "PS", "PB")

#: Table II: row = de term, column = e term, entry = output term of V.
TABLE_II = (
    ("PB", "PB", "PB", "PS", "ZE"),   # de = NB
    ("PB", "PS", "PS", "ZE", "NS"),   # de = NS
    ("PS", "PS", "ZE", "NS", "NS"),   # de = ZE
    ("PS", "ZE", "NS", "NS", "NB"),   # de = PS
    ("ZE", "NS", "NB", "NB", "NB"),   # de = PB
)


def rule_index_table(table=TABLE_II) -> np.ndarray:
    """Table II as integers (5, 5): ``[j, i]`` = index in :data:`TERMS` of the output of rule
    (e = TERMS[i], de = TERMS[j])."""
    if len(table) != 5 or any(len(row) != 5 for row in table):
        raise ValueError("table must be 5 rows of 5 terms")
    try:
        return np.array([[TERMS.index(t) for t in row] for row in table], dtype=np.intp)
    except ValueError:
        raise ValueError(f"table entries must be among {TERMS}") from None


def triangle_memberships(x, centres) -> np.ndarray:
    """Membership (…, K) of ``x`` (any shape) in K triangles peaked at the increasing ``centres``
    (K,), each reaching zero at its neighbours' centres; the first and last are shoulders (1
    beyond their centre). The memberships of any x sum to 1 (a fuzzy partition)."""
    c = as_float_array("centres", centres, (None,))
    if len(c) < 2 or np.any(np.diff(c) <= 0):
        raise ValueError("centres must be at least 2 strictly increasing values")
    x = np.clip(as_float_array("x", x), c[0], c[-1])
    k = np.clip(np.searchsorted(c, x, side="right") - 1, 0, len(c) - 2)   # left centre of x's interval
    t = (x - c[k]) / (c[k + 1] - c[k])
    mu = np.zeros(x.shape + (len(c),))
    np.put_along_axis(mu, k[..., None], (1 - t)[..., None], axis=-1)
    np.put_along_axis(mu, (k + 1)[..., None], t[..., None], axis=-1)
    return mu


@dataclass(frozen=True)
class SugenoController:
    """The 25-rule controller of Table II.

    ``e_range`` (m) and ``de_range`` (m/s): the centres of NB..PB are −1, −½, 0, ½, 1 times the
    range; inputs beyond it count as NB or PB. ``outputs`` (V): the singletons z_NB..z_PB.
    ``t_norm``: "product" (bilinear interpolation of the table) or "min" (simpful's default AND).
    """

    e_range: float = 0.10
    de_range: float = 0.30
    outputs: tuple = (-12.0, -6.0, 0.0, 6.0, 12.0)
    t_norm: str = "product"
    table: tuple = TABLE_II

    def __post_init__(self):
        positive("e_range", self.e_range)
        positive("de_range", self.de_range)
        z = as_float_array("outputs", self.outputs, (5,))
        if np.any(np.diff(z) < 0):
            raise ValueError("outputs must be non-decreasing from NB to PB")
        if self.t_norm not in ("product", "min"):
            raise ValueError(f"t_norm must be 'product' or 'min', got {self.t_norm!r}")
        idx = rule_index_table(self.table)
        # plain-float copies for the scalar path (a frozen dataclass: set once, here)
        ce, cd = self.centres
        object.__setattr__(self, "_ce", tuple(float(x) for x in ce))
        object.__setattr__(self, "_cd", tuple(float(x) for x in cd))
        object.__setattr__(self, "_z", tuple(tuple(float(z[k]) for k in row) for row in idx))

    @property
    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres (5,) of the e sets (m) and the de sets (m/s)."""
        u = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
        return u * self.e_range, u * self.de_range

    def firing_strengths(self, e, de) -> np.ndarray:
        """w (…, 5, 5): ``[..., j, i]`` = strength of rule (e = TERMS[i], de = TERMS[j])."""
        e = np.asarray(e, dtype=float)
        de = np.asarray(de, dtype=float)
        if not (np.all(np.isfinite(e)) and np.all(np.isfinite(de))):
            raise ValueError("e and de must be finite")
        ce, cd = self.centres
        me = triangle_memberships(e, ce)               # (…, 5) over i
        md = triangle_memberships(de, cd)              # (…, 5) over j
        if self.t_norm == "product":
            return md[..., :, None] * me[..., None, :]
        return np.minimum(md[..., :, None], me[..., None, :])

    def __call__(self, e, de):
        """V (V) for error ``e`` (m) and rate ``de`` (m/s), any broadcastable shapes: a float for
        two scalars (:meth:`scalar`), else an array (:meth:`batch`)."""
        if isinstance(e, (int, float)) and isinstance(de, (int, float)):
            return self.scalar(e, de)
        return self.batch(e, de)

    def scalar(self, e: float, de: float) -> float:
        """One evaluation in plain Python, the same inference as :meth:`batch`: only the (at most)
        2 × 2 rules around (e, de) fire, so V = Σ w z / Σ w over those four (with the product,
        Σ w = 1 and V is the bilinear interpolation of Table II)."""
        e, de = float(e), float(de)
        if not (math.isfinite(e) and math.isfinite(de)):
            raise ValueError("e and de must be finite")
        i, te = _locate(e, self._ce)
        j, td = _locate(de, self._cd)
        z0, z1 = self._z[j], self._z[j + 1]
        if self.t_norm == "product":
            return ((1.0 - td) * ((1.0 - te) * z0[i] + te * z0[i + 1])
                    + td * ((1.0 - te) * z1[i] + te * z1[i + 1]))
        w00, w01 = min(1.0 - td, 1.0 - te), min(1.0 - td, te)
        w10, w11 = min(td, 1.0 - te), min(td, te)
        return (w00 * z0[i] + w01 * z0[i + 1] + w10 * z1[i] + w11 * z1[i + 1]) / (w00 + w01 + w10 + w11)

    def batch(self, e, de):
        """V (V), vectorised over any broadcastable shapes of ``e`` (m) and ``de`` (m/s)."""
        e, de = np.broadcast_arrays(np.asarray(e, dtype=float), np.asarray(de, dtype=float))
        w = self.firing_strengths(e, de)
        z = np.asarray(self.outputs, dtype=float)[rule_index_table(self.table)]   # (5, 5)
        num = np.sum(w * z, axis=(-2, -1))
        den = np.sum(w, axis=(-2, -1))
        out = num / den                                # den > 0: the sets cover every input
        return float(out) if out.ndim == 0 else out


def _locate(x: float, c: tuple) -> tuple[int, float]:
    """(k, t): x (clipped to the centres' span) lies a fraction t of the way from c[k] to c[k+1]."""
    x = min(max(x, c[0]), c[-1])
    k = min(max(bisect_right(c, x) - 1, 0), len(c) - 2)
    return k, (x - c[k]) / (c[k + 1] - c[k])


def control_surface(controller: SugenoController, n: int = 41) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E, DE, V) grids (n, n) over 1.2 × the input ranges, for a surface or contour plot."""
    e = np.linspace(-1.2, 1.2, n) * controller.e_range
    de = np.linspace(-1.2, 1.2, n) * controller.de_range
    E, DE = np.meshgrid(e, de)
    return E, DE, controller(E, DE)


def simpful_system(controller: SugenoController):
    """The same controller built in simpful (the peer): 25 rule strings, triangles, crisp outputs.

    Call ``fs.set_variable("e", e); fs.set_variable("de", de); fs.Sugeno_inference(["V"])["V"]``.
    """
    from simpful import FuzzySet, FuzzySystem, LinguisticVariable, Triangular_MF

    fs = FuzzySystem(show_banner=False, operators=["AND_PRODUCT"] if controller.t_norm == "product" else None,
                     verbose=False)
    for name, centres in zip(("e", "de"), controller.centres):
        far = 1e6 * (centres[-1] - centres[0])         # shoulders: flat far beyond the last centre
        sets = []
        for k, term in enumerate(TERMS):
            a = centres[k - 1] if k > 0 else centres[0] - far
            c = centres[k + 1] if k < 4 else centres[-1] + far
            if k == 0:
                sets.append(FuzzySet(points=[[a, 1.0], [centres[0], 1.0], [c, 0.0]], term=term))
            elif k == 4:
                sets.append(FuzzySet(points=[[a, 0.0], [centres[4], 1.0], [c, 1.0]], term=term))
            else:
                sets.append(FuzzySet(function=Triangular_MF(a=a, b=centres[k], c=c), term=term))
        fs.add_linguistic_variable(name, LinguisticVariable(sets, universe_of_discourse=[centres[0], centres[-1]]))
    for term, z in zip(TERMS, controller.outputs):
        fs.set_crisp_output_value(term, float(z))
    rules = []
    idx = rule_index_table(controller.table)
    for j, dterm in enumerate(TERMS):
        for i, eterm in enumerate(TERMS):
            rules.append(f"IF (e IS {eterm}) AND (de IS {dterm}) THEN (V IS {TERMS[idx[j, i]]})")
    fs.add_rules(rules, verbose=False)
    return fs
