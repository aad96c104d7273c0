"""The DC-motor joint model of eq. (1), per joint, vectorised over joints (ROS-free).

State per joint: x1 = q (rad), x2 = dq/dt (rad/s), x3 = i motor current (A); input u
motor voltage (V)::

    x1' = x2
    x2' = a*x3 - b*x2 + c*sin(x1) + d2
    x3' = f(x) + g*u + D3,   f = -(R/L)*x3 - (Kb/L)*x2,   g = 1/L,   D3 = -d3/L

with ``a = n*Kt/Mt``, ``b = B/Mt``, ``c = N/Mt``. The same class serves as the true plant
model (arm_sim) and as the nominal model of the observer and the controllers.
"""

from dataclasses import dataclass

import numpy as np

from absmc_common.parameters import Param, per_joint

# Table I of the paper.
TABLE_I = {
    'Kt': 1.0,        # N·m/A
    'Mt': 0.0513,     # kg·m²
    'B': 0.015,       # N·m·s/rad
    'N': 0.3528,      # N·m
    'R': 0.075,       # Ω
    'Kb': 0.085,      # V·s/rad
    'L': 0.001,       # H
    'gear_ratio': 1.0,
}

_DOCS = {
    'Kt': ('motor torque constant', 'N*m/A'),
    'Mt': ('total inertia at the joint (link plus reflected rotor)', 'kg*m^2'),
    'B': ('viscous friction at the joint', 'N*m*s/rad'),
    'N': ('gravity coefficient: torque N*sin(q) at the joint', 'N*m'),
    'R': ('armature resistance', 'ohm'),
    'Kb': ('back-EMF constant, at the joint side', 'V*s/rad'),
    'L': ('armature inductance', 'H'),
    'gear_ratio': ('gear ratio n folded into a = n*Kt/Mt', ''),
}


def motor_parameters(prefix):
    """Return the :class:`Param` list of a per-joint motor model under ``prefix``.

    Every value is a per-joint array (one value broadcasts to every joint).
    """
    params = []
    for key, default in TABLE_I.items():
        description, unit = _DOCS[key]
        low = 0.0 if key == 'N' else 1e-12
        params.append(Param(f'{prefix}.{key}', [default], description + ', per joint', unit,
                            low=low))
    return params


@dataclass(frozen=True)
class MotorJointModel:
    """Per-joint coefficients of eq. (1), each an array of shape (n,).

    Attributes
    ----------
    a : ndarray, shape (n,)
        n*Kt/Mt in rad/(s²·A).
    b : ndarray, shape (n,)
        B/Mt in 1/s.
    c : ndarray, shape (n,)
        N/Mt in rad/s².
    g : ndarray, shape (n,)
        1/L in A/(V·s).
    r_over_l : ndarray, shape (n,)
        R/L in 1/s.
    kb_over_l : ndarray, shape (n,)
        Kb/L in A/rad.
    inductance : ndarray, shape (n,)
        L in H.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    g: np.ndarray
    r_over_l: np.ndarray
    kb_over_l: np.ndarray
    inductance: np.ndarray
    torque_per_amp: np.ndarray

    @classmethod
    def from_physical(cls, Kt, Mt, B, N, R, Kb, L, gear_ratio=1.0, joint_count=None):
        """Build the model from physical values (scalars or per-joint arrays), SI units."""
        values = dict(Kt=Kt, Mt=Mt, B=B, N=N, R=R, Kb=Kb, L=L, gear_ratio=gear_ratio)
        if joint_count is None:
            joint_count = max(np.size(v) for v in values.values())
        v = {key: per_joint(value, key, joint_count) for key, value in values.items()}
        torque_per_amp = v['gear_ratio'] * v['Kt']
        return cls(a=torque_per_amp / v['Mt'], b=v['B'] / v['Mt'], c=v['N'] / v['Mt'],
                   g=1.0 / v['L'], r_over_l=v['R'] / v['L'], kb_over_l=v['Kb'] / v['L'],
                   inductance=v['L'], torque_per_amp=torque_per_amp)

    @classmethod
    def from_parameters(cls, values, prefix, joint_count):
        """Build the model from validated parameters named ``prefix.Kt`` and so on."""
        # Broadcast here, so that a wrong length is named with its prefix (motor.Kt).
        return cls.from_physical(
            **{key: per_joint(values[f'{prefix}.{key}'], f'{prefix}.{key}', joint_count)
               for key in TABLE_I}, joint_count=joint_count)

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.a.size

    def f(self, dq, i):
        """Known electrical drift f(x) = -(R/L)*i - (Kb/L)*dq in A/s, shape (n,)."""
        return -self.r_over_l * i - self.kb_over_l * dq

    def phi2(self, q, dq, i):
        """Known part of x2': a*i - b*dq + c*sin(q) in rad/s², shape (n,)."""
        return self.a * i - self.b * dq + self.c * np.sin(q)

    def phi3(self, dq, i, u):
        """Known part of x3': f(x) + g*u in A/s, shape (n,)."""
        return self.f(dq, i) + self.g * u
