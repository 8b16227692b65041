"""Reference frames, quaternions, the seed's 3-1-2 Euler sequence and the pitch-axis angles vs NON.

Frame letters (used in every name of the package, e.g. ``omega_BN_B``, ``dcm_BO``, ``r_N_m``):

- **N** inertial (ECI, mean equator/equinox of date; x to the vernal equinox, z to the north pole).
- **E** Earth-fixed (rotates about z_N at ``earth_rate_rad_s``; GMST from the UTC epoch).
- **O** the seed's orbit (attitude) frame: z_O to the geocentre (-r/|r|), y_O along the negative orbit
  normal NON (-h/|h|, h = r x v), x_O = y_O x z_O (near the velocity).
- **B** body: x roll (magnetometer boom trails along -x), y pitch (trim boom along -y), z yaw (to Earth).
  B from O by the seed's 3-1-2 sequence: psi about z, then phi about x, then theta about y:
  ``dcm_BO = R_y(theta) R_x(phi) R_z(psi)`` with ``R_*`` the passive (frame) rotation matrices.
- **W** wind frame: x_W into the relative wind, z_W to the geocentre, y_W completing the triad (seed).

Conventions
-----------
``dcm_XY`` maps Y components to X components: ``v_X = dcm_XY @ v_Y``; its rows are the X axes in Y.
Quaternions are scalar-last ``[x, y, z, w]``. ``q_BN`` is the *passive* quaternion of ``dcm_BN``
(Shuster 1993, "A survey of attitude representations", Eq. 156):
``dcm = (w^2 - |e|^2) I + 2 e e^T - 2 w [e x]``. Numerically it is the same four numbers as the Hamilton
(active) quaternion ROS and scipy use for "orientation of B in N", i.e.
``scipy.spatial.transform.Rotation.from_quat(q_BN).as_matrix() == dcm_BN.T``.
``quat_mul(p, q)`` composes like the matrices: ``dcm(quat_mul(q_CB, q_BA)) = dcm_CB @ dcm_BA``
(Shuster's product; equals the Hamilton product ``q_BA * q_CB``).
Kinematics: ``dq_BN/dt = 1/2 * hamilton(q_BN, [omega_BN_B, 0])``.

Pitch axis vs NON: alpha = RA(+y_B) - RA(NON), delta = Dec(+y_B) - Dec(NON) (both in N). For small angles
and beta = argument of latitude the exact geometry of these frame definitions gives
``alpha sin i = phi cos(beta) - psi sin(beta)`` and ``delta = -phi sin(beta) - psi cos(beta)``, whose
inverse is exactly the seed's Eqs. 31-32: ``phi = alpha cos(beta) sin i - delta sin(beta)``,
``psi = -alpha sin(beta) sin i - delta cos(beta)`` (the matrix is its own inverse). The seed's signs agree
with our frames; the test checks the agreement to second order.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

from .kernel_cache import invalidate_stale


invalidate_stale(Path(__file__).resolve().parents[1])   # before any kernel is loaded (core/kernel_cache.py)

__all__ = [
    "quat_mul", "quat_hamilton", "dcm_from_quat", "quat_from_dcm", "quat_normalize",
    "rot_x", "rot_y", "rot_z", "dcm_312", "euler312_from_dcm", "dcm_ON", "ra_dec",
    "pitch_axis_ra_dec_rel_non", "rollyaw_from_ra_dec_small", "ra_dec_from_rollyaw_small", "wrap_pi",
]


@njit(cache=True)
def quat_hamilton(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p*q of scalar-last quaternions."""
    px, py, pz, pw = p[0], p[1], p[2], p[3]
    qx, qy, qz, qw = q[0], q[1], q[2], q[3]
    out = np.empty(4)
    out[0] = pw * qx + qw * px + py * qz - pz * qy
    out[1] = pw * qy + qw * py + pz * qx - px * qz
    out[2] = pw * qz + qw * pz + px * qy - py * qx
    out[3] = pw * qw - px * qx - py * qy - pz * qz
    return out


@njit(cache=True)
def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Composition of passive quaternions: dcm(quat_mul(q_CB, q_BA)) = dcm_CB @ dcm_BA (Shuster's product)."""
    return quat_hamilton(q, p)


@njit(cache=True)
def quat_normalize(q: np.ndarray) -> np.ndarray:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q / n


@njit(cache=True)
def dcm_from_quat(q: np.ndarray) -> np.ndarray:
    """Passive DCM of a scalar-last quaternion (Shuster 1993 Eq. 156): v_B = dcm(q_BN) @ v_N."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    c = np.empty((3, 3))
    c[0, 0] = w * w + x * x - y * y - z * z
    c[0, 1] = 2.0 * (x * y + w * z)
    c[0, 2] = 2.0 * (x * z - w * y)
    c[1, 0] = 2.0 * (x * y - w * z)
    c[1, 1] = w * w - x * x + y * y - z * z
    c[1, 2] = 2.0 * (y * z + w * x)
    c[2, 0] = 2.0 * (x * z + w * y)
    c[2, 1] = 2.0 * (y * z - w * x)
    c[2, 2] = w * w - x * x - y * y + z * z
    return c


@njit(cache=True)
def quat_from_dcm(c: np.ndarray) -> np.ndarray:
    """Inverse of dcm_from_quat (Shepperd's method, largest-component branch); returns w >= 0."""
    tr = c[0, 0] + c[1, 1] + c[2, 2]
    q = np.empty(4)
    if tr >= c[0, 0] and tr >= c[1, 1] and tr >= c[2, 2]:
        w = 0.5 * math.sqrt(1.0 + tr)
        q[3] = w
        q[0] = (c[1, 2] - c[2, 1]) / (4.0 * w)
        q[1] = (c[2, 0] - c[0, 2]) / (4.0 * w)
        q[2] = (c[0, 1] - c[1, 0]) / (4.0 * w)
    elif c[0, 0] >= c[1, 1] and c[0, 0] >= c[2, 2]:
        x = 0.5 * math.sqrt(1.0 + 2.0 * c[0, 0] - tr)
        q[0] = x
        q[3] = (c[1, 2] - c[2, 1]) / (4.0 * x)
        q[1] = (c[0, 1] + c[1, 0]) / (4.0 * x)
        q[2] = (c[0, 2] + c[2, 0]) / (4.0 * x)
    elif c[1, 1] >= c[2, 2]:
        y = 0.5 * math.sqrt(1.0 + 2.0 * c[1, 1] - tr)
        q[1] = y
        q[3] = (c[2, 0] - c[0, 2]) / (4.0 * y)
        q[0] = (c[0, 1] + c[1, 0]) / (4.0 * y)
        q[2] = (c[1, 2] + c[2, 1]) / (4.0 * y)
    else:
        z = 0.5 * math.sqrt(1.0 + 2.0 * c[2, 2] - tr)
        q[2] = z
        q[3] = (c[0, 1] - c[1, 0]) / (4.0 * z)
        q[0] = (c[0, 2] + c[2, 0]) / (4.0 * z)
        q[1] = (c[1, 2] + c[2, 1]) / (4.0 * z)
    if q[3] < 0.0:
        q = -q
    return q


@njit(cache=True)
def rot_x(a: float) -> np.ndarray:
    """Passive rotation by angle a (rad) about x."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


@njit(cache=True)
def rot_y(a: float) -> np.ndarray:
    """Passive rotation by angle a (rad) about y."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


@njit(cache=True)
def rot_z(a: float) -> np.ndarray:
    """Passive rotation by angle a (rad) about z."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


@njit(cache=True)
def dcm_312(psi: float, phi: float, theta: float) -> np.ndarray:
    """dcm_BO = R_y(theta) R_x(phi) R_z(psi): the seed's 3-1-2 sequence (yaw psi, roll phi, pitch theta), rad."""
    cps, sps = math.cos(psi), math.sin(psi)
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    c = np.empty((3, 3))
    c[0, 0] = cth * cps - sth * sph * sps
    c[0, 1] = cth * sps + sth * sph * cps
    c[0, 2] = -sth * cph
    c[1, 0] = -cph * sps
    c[1, 1] = cph * cps
    c[1, 2] = sph
    c[2, 0] = sth * cps + cth * sph * sps
    c[2, 1] = sth * sps - cth * sph * cps
    c[2, 2] = cth * cph
    return c


@njit(cache=True)
def euler312_from_dcm(c: np.ndarray) -> tuple[float, float, float]:
    """(psi, phi, theta) in rad from dcm_BO = R_y(theta) R_x(phi) R_z(psi); phi in [-pi/2, pi/2]."""
    s = min(1.0, max(-1.0, c[1, 2]))
    phi = math.asin(s)
    psi = math.atan2(-c[1, 0], c[1, 1])
    theta = math.atan2(-c[0, 2], c[2, 2])
    return psi, phi, theta


@njit(cache=True)
def dcm_ON(r_N: np.ndarray, v_N: np.ndarray) -> np.ndarray:
    """dcm_ON from position r_N (m) and velocity v_N (m/s): rows x_O, y_O, z_O in N (see module docstring)."""
    rn = math.sqrt(r_N[0] ** 2 + r_N[1] ** 2 + r_N[2] ** 2)
    z = -r_N / rn
    h = np.cross(r_N, v_N)
    hn = math.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
    y = -h / hn
    x = np.cross(y, z)
    c = np.empty((3, 3))
    c[0, :] = x
    c[1, :] = y
    c[2, :] = z
    return c


@njit(cache=True)
def wrap_pi(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@njit(cache=True)
def ra_dec(u_N: np.ndarray) -> tuple[float, float]:
    """Right ascension and declination (rad) of a direction in N."""
    n = math.sqrt(u_N[0] ** 2 + u_N[1] ** 2 + u_N[2] ** 2)
    return math.atan2(u_N[1], u_N[0]), math.asin(min(1.0, max(-1.0, u_N[2] / n)))


@njit(cache=True)
def pitch_axis_ra_dec_rel_non(dcm_BN: np.ndarray, r_N: np.ndarray, v_N: np.ndarray) -> tuple[float, float]:
    """Exact (alpha, delta) rad: RA and Dec of the body pitch axis +y_B minus those of NON = -h/|h|."""
    y_B_N = dcm_BN[1, :].copy()
    non = -np.cross(r_N, v_N)
    ra_y, dec_y = ra_dec(y_B_N)
    ra_n, dec_n = ra_dec(non)
    return wrap_pi(ra_y - ra_n), dec_y - dec_n


def rollyaw_from_ra_dec_small(alpha: np.ndarray | float, delta: np.ndarray | float,
                              beta: np.ndarray | float, incl: float) -> tuple[np.ndarray, np.ndarray]:
    """Seed Eqs. 31-32: (phi, psi) rad from relative RA alpha, Dec delta, argument of latitude beta, incl. i."""
    phi = alpha * np.cos(beta) * np.sin(incl) - delta * np.sin(beta)   # Eq. 31
    psi = -alpha * np.sin(beta) * np.sin(incl) - delta * np.cos(beta)  # Eq. 32
    return phi, psi


def ra_dec_from_rollyaw_small(phi: np.ndarray | float, psi: np.ndarray | float,
                              beta: np.ndarray | float, incl: float) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of Eqs. 31-32 (the 2x2 matrix is an involution): (alpha, delta) rad from roll phi, yaw psi."""
    alpha = (phi * np.cos(beta) - psi * np.sin(beta)) / np.sin(incl)
    delta = -phi * np.sin(beta) - psi * np.cos(beta)
    return alpha, delta
