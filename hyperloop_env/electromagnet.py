r"""The levitation electromagnet behind the force: parameters, force law, flux and energy.

The thesis treats each bogie's magnet as an ideal force actuator (section 2.3.3). This module
is the magnet it idealises: one U-shaped electromagnet per bogie, attracting the guideway
rail across two air gaps in series. It knows nothing of the tube, the pod or the env; the
time stepping of its coil is in :mod:`hyperloop_env.electromagnet_step`.

Model (ideal magnetic circuit, iron infinitely permeable and unsaturated, no fringing)
------------------------------------------------------------------------------------------
Ampere's law around the circuit through the core and both gaps of length :math:`g` gives
:math:`N i = 2 g H_{gap}`, so the gap flux density, the flux linkage and the inductance are

.. math::

    B = \frac{\mu_0 N i}{2 g}, \qquad
    \lambda = N B A + L_\sigma i = L(g)\, i, \qquad
    L(g) = \frac{\mu_0 N^2 A}{2 g} + L_\sigma ,

with :math:`A` the area of ONE pole face (the flux crosses two faces, each of area A) and
:math:`L_\sigma` an optional gap-independent leakage inductance (its flux does not cross the
gap, so it stores energy but makes no force). The co-energy is
:math:`W'(i, g) = \tfrac12 L(g) i^2`, the stored energy :math:`W(\lambda, g) = \lambda^2 /
(2 L(g))` (equal, the material being linear), and the attraction is

.. math::

    F = -\left.\frac{\partial W'}{\partial g}\right|_i = k \left(\frac{i}{g}\right)^2,
    \qquad k = \frac{\mu_0 N^2 A}{4},

the same as the Maxwell stress :math:`2 \cdot B^2 A / (2\mu_0) = B^2 A/\mu_0` on the two
faces. Without leakage the force at fixed flux does not depend on the gap,
:math:`F = \lambda^2/(\mu_0 N^2 A)`: the negative stiffness is a constant-current property.

Sign convention (:mod:`hyperloop_env.conventions`): F >= 0 is attraction; it lifts the bogie
(-F on it) and pulls the guideway down (+F on it). The gap is :math:`g = g_0 + e`.

Nominal point and linearisation
-------------------------------
At the nominal gap :math:`g_0` the current that holds the nominal force :math:`F_0` is
:math:`i_0 = g_0 \sqrt{F_0 / k}`; then :math:`B_0 = \mu_0 N i_0 / (2 g_0) = \sqrt{\mu_0 F_0 /
A}` (independent of N). Linearised, :math:`\delta F = k_i\, \delta i - k_s\, \delta e` with the
negative stiffness :math:`k_s = 2 F_0 / g_0` and the current gain :math:`k_i = 2 F_0 / i_0`.

Baseline parameters (:data:`BASELINE_ELECTROMAGNET`), per bogie of the thesis pod
----------------------------------------------------------------------------------
========================  =============  ===================================================
quantity                  value          source and scaling
========================  =============  ===================================================
nominal gap g0            10 mm          Transrapid: "nominally 10 mm" (transrapid.de,
                                         Levitation System page); Shanghai line 8-12 mm
                                         (traintrackers.com, SMT model page)
nominal force F0          10,300.5 N     thesis pod (Table 2.2, ``BASELINE_POD``): total
                                         mass 21,000 kg x 9.81 / 20 bogies
magnet length             1.0 m          the bogie pitch, pod length 20 m / 20 bogies
pole area A (one face)    0.013 m^2      chosen for B0 near 1 T: A = mu0 F0 / B0^2 =
                                         0.01294 m^2 at B0 = 1 T, rounded; pole width
                                         A / length = 13 mm
turns N                   640            scaled from the urban-maglev levitation magnet of
                                         Li et al. 2015 (N = 270, i0 = 25 A at 10 mm,
                                         current limit 60 A; parameters as transcribed in
                                         the public repository Sailero/MaglevCoupledDynamics,
                                         configs/default.yaml and docs/references/
                                         two_point_original_matlab.txt, cited there as
                                         DOI 10.1155/2015/709583): keep the published
                                         nominal current, so N = 2 g0 B0 / (mu0 i0) =
                                         15,881 A-turns / 25 A = 635, rounded to 640
current limit i_max       60 A           the same source's current limit (60 A at
                                         i0 = 25 A, ratio 2.4); ours i0 = 24.8 A
resistance R              1.86 ohm       not published with the above; designed: copper
                                         (1.72e-8 ohm m), nominal current density
                                         2 A/mm^2 (air-cooled continuous rating), so
                                         copper area N i0 / J = 79 cm^2, mean turn length
                                         2.1 m (around a 1 m pole leg):
                                         R = rho N^2 l_turn / A_cu
voltage limit V_max       330 V          design choice: about 7 x the nominal voltage
                                         R i0 = 46 V (forcing headroom of a levitation
                                         chopper); not a published figure
leakage L_sigma           0 H            not modelled by default
========================  =============  ===================================================

The published electrical data that could be found (Li et al. via the repository above) fix
the current scale; no published coil resistance or chopper voltage for such a magnet was
found through the project's search tool, so R and V_max are designed values and are named
as such. With copper at fixed current density the time constant
:math:`L_0/R = \mu_0 A A_{cu} / (2 g_0 \rho\, l_{turn})` does not depend on N: it is a
property of the magnet's size, not of the winding choice.

Derived baseline values (printed by ``python -m hyperloop_env.electromagnet``):
k = 1.6728e-3 N m^2/A^2, i0 = 24.81 A, B0 = 0.998 T, L0 = 0.3346 H, L0/R = 0.180 s,
k_s = 2.0601e6 N/m, k_i = 830.2 N/A, nominal voltage 46.2 V, coil loss R i0^2 = 1.145 kW
per bogie (1.09 kW per tonne of pod).

Caveats. With a 13 mm pole and a 10 mm gap, fringing would add effective area (the real
force at a given current is larger than this model's); at the current limit and nominal gap
B reaches 2.4 T, well past saturation of electrical steel (about 1.6 T), so large currents at
small gaps are optimistic. Both are limits of the ideal circuit the issue specifies.

Examples
--------
>>> from hyperloop_env.electromagnet import BASELINE_ELECTROMAGNET as em, force, current_for_force
>>> round(em.nominal_current, 2)
24.81
>>> round(float(force(em, em.nominal_current, em.nominal_gap)), 1)
10300.5
>>> round(float(current_for_force(em, em.nominal_force, em.nominal_gap)), 2)
24.81
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .params import BASELINE_POD, PIDGains
from .validation import ParameterError, check, non_negative_float, positive_float

__all__ = [
    "BASELINE_ELECTROMAGNET",
    "DESIGN_BOGIE_ACC",
    "MU0",
    "ElectromagnetParams",
    "coenergy",
    "current_for_force",
    "current_from_flux",
    "flux_linkage",
    "force",
    "force_law",
    "inductance_law",
    "inverse_force_law",
    "linear_model",
    "magnetic_energy",
    "slew_limited_gains",
]

#: Vacuum permeability mu0 [H/m] (the pre-2019 exact value; the SI 2019 value differs by
#: 5.5e-10 relative, far below every tolerance here).
MU0: float = 4.0e-7 * math.pi


# ---------------------------------------------------------------- formulas on plain numbers
# Written once, used here on floats or arrays and compiled by electromagnet_step.
def force_law(k, current, gap):
    """Attraction ``k (i / g)^2`` [N] for force constant k [N m^2/A^2], current [A], gap [m]."""
    return k * (current / gap) ** 2


def inductance_law(c, leakage, gap):
    """Coil inductance ``c / g + L_sigma`` [H]; ``c = mu0 N^2 A / 2`` [H m]."""
    return c / gap + leakage


def inverse_force_law(k, force_demand, gap):
    """Current [A] that gives ``force_demand`` [N] at ``gap`` [m]: ``g sqrt(F / k)``, F < 0 -> 0."""
    return gap * np.sqrt(np.maximum(force_demand, 0.0) / k)


def _baseline_nominal_force() -> float:
    return float(BASELINE_POD.weight / BASELINE_POD.n_bogies)


@dataclass(frozen=True)
class ElectromagnetParams:
    """One bogie's levitation electromagnet (ideal U-magnet, two air gaps).

    Parameters
    ----------
    turns : float
        Number of turns N of the whole coil [-] (> 0; an effective number, so not forced
        to be an integer).
    pole_area : float
        Area A of one pole face [m^2]; the flux crosses two such faces.
    resistance : float
        Coil resistance R [ohm].
    voltage_max : float
        Supply (chopper) voltage limit V_max [V]; the coil voltage is clipped to +-V_max.
    current_max : float
        Current limit i_max [A]; the chopper keeps 0 <= i <= i_max.
    nominal_gap : float
        Set-point gap g0 [m].
    nominal_force : float
        Force F0 [N] the magnet holds at the nominal point; default the thesis pod's static
        share per bogie, total weight / n_bogies = 10,300.5 N.
    leakage_inductance : float
        Gap-independent leakage inductance L_sigma [H] (>= 0); stores energy, makes no force.
    magnet_length : float
        Magnet length along the track [m] (documentation and :attr:`pole_width`; does not
        enter the dynamics).

    Raises
    ------
    ParameterError
        (a ``ValueError``) naming the parameter, its value and the allowed range, for a
        non-positive N, A, R, V_max, i_max, g0, F0 or length, a negative leakage, or a
        nominal point that needs more current than ``current_max`` or more voltage than
        ``voltage_max``.
    """

    turns: float = 640.0
    pole_area: float = 0.013
    resistance: float = 1.86
    voltage_max: float = 330.0
    current_max: float = 60.0
    nominal_gap: float = 0.010
    nominal_force: float = _baseline_nominal_force()
    leakage_inductance: float = 0.0
    magnet_length: float = 1.0

    def __post_init__(self) -> None:
        positive_float("turns", self.turns)
        positive_float("pole_area", self.pole_area, "m^2")
        positive_float("resistance", self.resistance, "ohm")
        positive_float("voltage_max", self.voltage_max, "V")
        positive_float("current_max", self.current_max, "A")
        positive_float("nominal_gap", self.nominal_gap, "m")
        positive_float("nominal_force", self.nominal_force, "N")
        non_negative_float("leakage_inductance", self.leakage_inductance, "H")
        positive_float("magnet_length", self.magnet_length, "m")
        i0 = self.nominal_current
        check("current_max", self.current_max, self.current_max >= i0,
              f">= {i0:.6g} A, the nominal current that holds nominal_force="
              f"{self.nominal_force:.6g} N at nominal_gap={self.nominal_gap:.6g} m")
        v0 = self.nominal_voltage
        check("voltage_max", self.voltage_max, self.voltage_max > v0,
              f"> {v0:.6g} V, the nominal voltage R i0 that holds the nominal point")

    # ------------------------------------------------------------ constants of the circuit
    @property
    def force_constant(self) -> float:
        """k = mu0 N^2 A / 4 [N m^2/A^2], so that F = k (i / g)^2."""
        return MU0 * self.turns**2 * self.pole_area / 4.0

    @property
    def inductance_coefficient(self) -> float:
        """c = mu0 N^2 A / 2 = 2 k [H m], so that L(g) = c / g + L_sigma."""
        return 2.0 * self.force_constant

    def inductance(self, gap):
        """L(g) = mu0 N^2 A / (2 g) + L_sigma [H] at ``gap`` [m] (float or array)."""
        return inductance_law(self.inductance_coefficient, self.leakage_inductance, gap)

    # ------------------------------------------------------------ the nominal point
    @property
    def nominal_current(self) -> float:
        """i0 = g0 sqrt(F0 / k) [A]."""
        return float(inverse_force_law(self.force_constant, self.nominal_force, self.nominal_gap))

    @property
    def nominal_flux_density(self) -> float:
        """B0 = mu0 N i0 / (2 g0) [T] in the gaps (= sqrt(mu0 F0 / A))."""
        return MU0 * self.turns * self.nominal_current / (2.0 * self.nominal_gap)

    @property
    def nominal_inductance(self) -> float:
        """L0 = L(g0) [H]."""
        return float(self.inductance(self.nominal_gap))

    @property
    def nominal_flux_linkage(self) -> float:
        """lambda0 = L0 i0 [Wb]."""
        return self.nominal_inductance * self.nominal_current

    @property
    def nominal_voltage(self) -> float:
        """u0 = R i0 [V], the voltage that holds the nominal point."""
        return self.resistance * self.nominal_current

    @property
    def nominal_power(self) -> float:
        """Coil loss at the nominal point, R i0^2 [W]."""
        return self.resistance * self.nominal_current**2

    @property
    def time_constant(self) -> float:
        """Coil time constant L0 / R [s] at the nominal gap."""
        return self.nominal_inductance / self.resistance

    @property
    def negative_stiffness(self) -> float:
        """k_s = -dF/dg at constant current = 2 F0 / g0 [N/m]."""
        return 2.0 * self.nominal_force / self.nominal_gap

    @property
    def current_gain(self) -> float:
        """k_i = dF/di at constant gap = 2 F0 / i0 [N/A]."""
        return 2.0 * self.nominal_force / self.nominal_current

    @property
    def force_slew_rate(self) -> float:
        """Fastest rise of the force at the nominal point, k_i (V_max - R i0) / L0 [N/s].

        Linearised, the supply at +V_max and the gap held: the current rises at
        (V_max - R i0) / L0 and each ampere adds k_i. 7.0e5 N/s for the baseline magnet.
        """
        return self.current_gain * (self.voltage_max - self.nominal_voltage) \
            / self.nominal_inductance

    @property
    def pole_width(self) -> float:
        """Pole width A / magnet_length [m]."""
        return self.pole_area / self.magnet_length


#: The baseline magnet of one bogie of the thesis pod (table in the module docstring).
BASELINE_ELECTROMAGNET = ElectromagnetParams()


# ---------------------------------------------------------------- pure functions of the state
def force(params: ElectromagnetParams, current, gap):
    """Attraction F = k (i / g)^2 [N] at ``current`` [A] and ``gap`` [m] (floats or arrays)."""
    return force_law(params.force_constant, current, gap)


def flux_linkage(params: ElectromagnetParams, current, gap):
    """lambda = L(g) i [Wb]."""
    return params.inductance(gap) * current


def current_from_flux(params: ElectromagnetParams, flux, gap):
    """i = lambda / L(g) [A]."""
    return flux / params.inductance(gap)


def magnetic_energy(params: ElectromagnetParams, flux, gap):
    """Stored energy W(lambda, g) = lambda^2 / (2 L(g)) [J] (gap and leakage fields)."""
    return flux**2 / (2.0 * params.inductance(gap))


def coenergy(params: ElectromagnetParams, current, gap):
    """Co-energy W'(i, g) = L(g) i^2 / 2 [J]; F = -dW'/dg at constant i."""
    return 0.5 * params.inductance(gap) * current**2


def current_for_force(params: ElectromagnetParams, force_demand, gap):
    """Inverse force law in closed form: i = g sqrt(F / k) [A]; a negative demand gives 0.

    This is Hardt's lookup table (thesis fig. 2.4) without the table: exact for the model.
    """
    return inverse_force_law(params.force_constant, force_demand, gap)


def linear_model(params: ElectromagnetParams, mass: float, stiffness: float = 0.0,
                 damping: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    r"""Magnet and a point mass under a rigid guideway, linearised at the nominal point.

    The mass hangs from the magnet and is tied to a fixed body by a spring ``stiffness``
    and damper ``damping`` (the bogie's secondary suspension with the body held still;
    zero for a free mass). State :math:`x = [\delta e, \delta\dot e, \delta i]` (gap
    deviation [m], its rate [m/s], current deviation [A]), input the coil voltage deviation
    :math:`\delta u` [V]:

    .. math::

        m\,\delta\ddot e = k_s\,\delta e - k_i\,\delta i - k\,\delta e - c\,\delta\dot e,
        \qquad
        L_0\,\delta\dot i = \delta u - R\,\delta i
        + \frac{L_0 - L_\sigma}{g_0}\, i_0\, \delta\dot e,

    the last term being the motional voltage :math:`-i_0\,L'(g_0)\,\dot e`.

    Returns
    -------
    a : ndarray, shape (3, 3)
    b : ndarray, shape (3, 1)
    """
    positive_float("mass", mass, "kg")
    non_negative_float("stiffness", stiffness, "N/m")
    non_negative_float("damping", damping, "N s/m")
    l0 = params.nominal_inductance
    lm = l0 - params.leakage_inductance  # the gap (magnetising) part of L0
    i0, g0 = params.nominal_current, params.nominal_gap
    a = np.array([
        [0.0, 1.0, 0.0],
        [(params.negative_stiffness - stiffness) / mass, -damping / mass,
         -params.current_gain / mass],
        [0.0, lm * i0 / (g0 * l0), -params.resistance / l0],
    ])
    b = np.array([[0.0], [0.0], [1.0 / l0]])
    return a, b


#: Bogie acceleration [m/s^2] at which a force loop's derivative term may ask for the coil's
#: fastest force rise (:func:`slew_limited_gains`; about 2 x the RMS bogie acceleration of
#: the ideal-actuator PID on the irregular guideway, 31 m/s^2; ``docs/EMS.md`` section 7.1).
DESIGN_BOGIE_ACC = 60.0


def slew_limited_gains(gains: PIDGains, magnet: ElectromagnetParams, n_bogies: int,
                       design_acc: float = DESIGN_BOGIE_ACC) -> PIDGains:
    r"""``gains`` with the per-bogie derivative gain capped at :math:`\dot F_{max}/a`.

    A PID's derivative term asks for a force rate :math:`k_d\,\ddot e`; the coil can
    raise its force at most at :math:`\dot F_{max} = k_i (V_{max} - R i_0)/L_0`
    (:attr:`ElectromagnetParams.force_slew_rate`, 7.0e5 N/s at the baseline), so the
    per-bogie :math:`k_d` is capped at :math:`\dot F_{max}/a` for a design bogie
    acceleration :math:`a`. A property of the magnet, used by the ``cascade`` controller
    and as the default base PID of ``HyperloopEMS-v0``'s residual mode.

    Parameters
    ----------
    gains : PIDGains
        Vehicle gains.
    magnet : ElectromagnetParams
        The coil.
    n_bogies : int
    design_acc : float
        Design bogie acceleration a [m/s^2] (> 0).

    Returns
    -------
    PIDGains
        ``gains`` itself when the cap is inactive, else a copy with a smaller ``kd``.

    Raises
    ------
    ParameterError
        ``design_acc`` not > 0.

    Examples
    --------
    >>> from hyperloop_env.params import TABLE_4_1
    >>> g = slew_limited_gains(TABLE_4_1, BASELINE_ELECTROMAGNET, 20)
    >>> round(g.per_bogie(20)[2]), round(TABLE_4_1.per_bogie(20)[2])
    (11739, 24248)
    """
    if not design_acc > 0:
        raise ParameterError(f"design_acc={design_acc} is invalid: allowed range is > 0 m/s^2")
    kd_max = magnet.force_slew_rate / float(design_acc)
    kd = gains.per_bogie(n_bogies)[2]
    if kd <= kd_max:
        return gains
    return replace(gains, kd=gains.kd * kd_max / kd)


def _summary(params: ElectromagnetParams = BASELINE_ELECTROMAGNET) -> str:
    pod = BASELINE_POD
    rows = [
        ("force constant k [N m^2/A^2]", params.force_constant),
        ("nominal current i0 [A]", params.nominal_current),
        ("nominal flux density B0 [T]", params.nominal_flux_density),
        ("nominal inductance L0 [H]", params.nominal_inductance),
        ("time constant L0/R [s]", params.time_constant),
        ("negative stiffness k_s [N/m]", params.negative_stiffness),
        ("current gain k_i [N/A]", params.current_gain),
        ("nominal voltage R i0 [V]", params.nominal_voltage),
        ("nominal coil loss R i0^2 [W]", params.nominal_power),
        ("levitation power [W per tonne of pod]",
         params.nominal_power * pod.n_bogies / (pod.total_mass / 1000.0)),
        ("pole width [m]", params.pole_width),
    ]
    a, _ = linear_model(params, pod.bogie_mass, pod.bogie_stiffness, pod.bogie_damping)
    a0, _ = linear_model(params, pod.bogie_mass)
    rows.append(("unstable pole, bogie + suspension to fixed body [1/s]",
                 float(np.max(np.linalg.eigvals(a).real))))
    rows.append(("unstable pole, free bogie mass [1/s]", float(np.max(np.linalg.eigvals(a0).real))))
    return "\n".join(f"{name:55s} {value:.6g}" for name, value in rows)


if __name__ == "__main__":
    print(_summary())
