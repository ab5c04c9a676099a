"""Operating conditions of a scene's breakage phase, read the way needle-dem's work clock reads
them (dem/run/Runner.cpp): W = omega t sigma_lid/sigma_Y with omega the impeller's rotation rate
in rad/s, sigma_lid the lid servo's stress and sigma_Y the largest tensile strength of any material."""
import math
from dataclasses import dataclass

from .errors import InputError


@dataclass
class BreakageConditions:
    phase_index: int
    phase_name: str
    omega_rad_s: float
    sigma_lid: float
    sigma_y: float

    @property
    def sigma_ratio(self):
        return self.sigma_lid / self.sigma_y

    @property
    def work_rate(self):
        """dW/dt while breakage is on (1/s)."""
        return self.omega_rad_s * self.sigma_ratio


def _role_wall(scene, role):
    names = [w.get("name") for w in scene.get("walls", []) if w.get("role") == role]
    return names[0] if names else None


def _rotation(action):
    rot = action["rotate"]
    if "rpm" in rot:
        return float(rot["rpm"]) * 2 * math.pi / 60
    return float(rot["rad_s"])


def _apply(state, action, is_lid):
    """One phase's action on one wall, in the order needle-dem applies it."""
    if action.get("stop"):
        state["omega"] = 0.0
        if is_lid:
            state["stress"] = 0.0
    if "rotate" in action:
        state["omega"] = _rotation(action)
    if "servo" in action and is_lid:
        state["stress"] = float(action["servo"].get("stress", 0.0))


def breakage_conditions(scene, where):
    """The conditions in force when breakage is enabled; `where` names the file in errors."""
    phases = scene.get("phases", [])
    start = next((k for k, p in enumerate(phases) if p.get("breakage")), None)
    if start is None:
        raise InputError(where, "/phases: no phase has \"breakage\": true (a DEM run without breakage)")
    impeller, lid = _role_wall(scene, "impeller"), _role_wall(scene, "lid")
    if impeller is None or lid is None:
        raise InputError(where, "/walls: W = omega t sigma_lid/sigma_Y needs a wall with role \"impeller\" and one with role \"lid\"")
    walls = {impeller: {"omega": 0.0}, lid: {"stress": 0.0}}
    for p in phases[: start + 1]:
        for name, action in p.get("walls", {}).items():
            if name in walls:
                _apply(walls[name], action, name == lid)
    sigma_y = max((float(m.get("tensile_strength", 0.0)) for m in scene.get("materials", [])), default=0.0)
    cond = BreakageConditions(start, phases[start].get("name", str(start)), abs(walls[impeller]["omega"]),
                              walls[lid]["stress"], sigma_y)
    if not (cond.sigma_y > 0):
        raise InputError(where, "/materials: no material has a tensile_strength > 0, so W is undefined")
    if not (cond.omega_rad_s > 0 and cond.sigma_lid > 0):
        raise InputError(where, f"/phases/{start}: when breakage starts the impeller turns at {cond.omega_rad_s} rad/s and the lid "
                                f"servo stress is {cond.sigma_lid} Pa; W stays 0 unless both are > 0 (a servo given as a force has no stress)")
    return cond
