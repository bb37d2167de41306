"""Aircraft: loading by name, geometry, mass properties, and mass & balance (weight and cg as h).

The lab's own JSBSim root (:func:`lab.flight.jsbsim_io.lab_root`) is searched before the fleet shipped
with the ``jsbsim`` wheel. A lab aircraft may carry a ``lab.toml`` beside its XML that says how h is
referenced (the leading edge of its mean aerodynamic chord), which point masses are ballast and
payload, and which lab properties (tab, stick force, elevator mode) it provides.

cg position ``h`` is a fraction of the mean chord c̄ from the leading edge of the MAC (Cook §1).
For stock aircraft, whose XML does not give that leading edge, the aerodynamic reference point
AERORP is taken as the quarter-chord point: h = 0.25 + (x_cg − x_AERORP)/c̄. JSBSim's structural
x axis points aft, so a larger x is further aft and a larger h.
"""
from __future__ import annotations

import difflib
import math
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path


from .. import units as U
from ..errors import (
    CgOutOfRangeError,
    FlightConditionError,
    UnknownAircraftError,
    WeightOutOfRangeError,
)
from . import jsbsim_io

__all__ = [
    "AircraftInfo",
    "Geometry",
    "MassProperties",
    "Aircraft",
    "list_aircraft",
    "find_aircraft",
]

_LENGTH_TO_M = {"IN": U.IN_TO_M, "FT": U.FT_TO_M, "M": 1.0, "CM": 0.01, "MM": 0.001}
_MASS_TO_KG = {"LBS": U.LB_TO_KG, "KG": 1.0, "SLUG": U.SLUG_TO_KG}


@lru_cache(maxsize=1)
def _fleet() -> dict:
    with resources.files("lab.data").joinpath("fleet.toml").open("rb") as f:
        return tomllib.load(f).get("aircraft", {})


@dataclass(frozen=True)
class AircraftInfo:
    """One aircraft the lab can load.

    Attributes
    ----------
    name : str
        Name as given to :meth:`Aircraft.load`.
    source : {"lab", "jsbsim"}
        The lab's own root or the shipped fleet.
    xml_path : Path
    description : str
    trims : bool
        False when the aircraft is known not to trim as shipped.
    """

    name: str
    source: str
    xml_path: Path
    description: str = ""
    trims: bool = True


def _aircraft_in(root: Path, source: str) -> dict[str, AircraftInfo]:
    out = {}
    adir = root / "aircraft"
    if not adir.is_dir():
        return out
    for d in sorted(adir.iterdir()):
        xml = d / f"{d.name}.xml"
        if not xml.is_file():
            continue
        desc, trims = "", True
        if source == "lab":
            meta = _lab_meta(d)
            desc = meta.get("description", "")
            trims = bool(meta.get("trims", True))
        else:
            f = _fleet().get(d.name, {})
            desc = f.get("note", "")
            trims = bool(f.get("trims", True))
        out[d.name] = AircraftInfo(d.name, source, xml, desc, trims)
    return out


def _lab_meta(aircraft_dir: Path) -> dict:
    p = aircraft_dir / "lab.toml"
    if not p.is_file():
        return {}
    with p.open("rb") as f:
        return tomllib.load(f)


def list_aircraft() -> list[AircraftInfo]:
    """Every loadable aircraft: the lab's own first (in ``lab.toml`` ``order``), then the shipped fleet."""
    lab = _aircraft_in(jsbsim_io.lab_root(), "lab")
    shipped = _aircraft_in(jsbsim_io.shipped_root(), "jsbsim")
    lab_sorted = sorted(lab.values(), key=lambda a: (_lab_meta(a.xml_path.parent).get("order", 100), a.name))
    return lab_sorted + [a for n, a in shipped.items() if n not in lab]


def find_aircraft(name: str) -> AircraftInfo:
    """Resolve an aircraft name (lab root first, then the shipped fleet).

    Raises
    ------
    UnknownAircraftError
        Listing the closest known names.
    """
    known = {a.name: a for a in reversed(list_aircraft())}  # lab entries win
    if name in known:
        return known[name]
    lower = {n.lower(): n for n in known}
    if name.lower() in lower:
        return known[lower[name.lower()]]
    close = difflib.get_close_matches(name, list(known), n=5, cutoff=0.5)
    close += [n for n in known if name.lower() in n.lower() and n not in close]
    hint = f" Closest names: {', '.join(close[:6])}." if close else ""
    raise UnknownAircraftError(
        f"unknown aircraft {name!r}: it is neither in the lab's root ({jsbsim_io.lab_root() / 'aircraft'}) "
        f"nor in the shipped JSBSim fleet.{hint} Run `flightlab aircraft` to list them all."
    )


@dataclass(frozen=True)
class Geometry:
    """Reference geometry [SI].

    Attributes
    ----------
    S_m2, b_m, cbar_m : float
        Wing reference area, span and mean aerodynamic chord.
    x_aerorp_m : float
        Aerodynamic reference point, structural x (aft positive) [m].
    x_lemac_m : float
        Leading edge of the MAC used for h [m]; AERORP − c̄/4 for stock aircraft.
    h_reference : str
        How h is referenced, in words (every report states it).
    x_extent_m : (float, float)
        Fore and aft limits of the structure as far as the XML locates anything [m]; ballast stations.
    """

    S_m2: float
    b_m: float
    cbar_m: float
    x_aerorp_m: float
    x_lemac_m: float
    h_reference: str
    x_extent_m: tuple[float, float]

    @property
    def aspect_ratio(self) -> float:
        return self.b_m**2 / self.S_m2

    def h_of_x(self, x_m: float) -> float:
        """cg fraction of c̄ for a structural x station [m]."""
        return (x_m - self.x_lemac_m) / self.cbar_m

    def x_of_h(self, h: float) -> float:
        """Structural x station [m] of a cg fraction h of c̄."""
        return self.x_lemac_m + h * self.cbar_m


@dataclass(frozen=True)
class MassProperties:
    """Mass properties at the current loading [SI]."""

    mass_kg: float
    weight_N: float
    x_cg_m: float
    y_cg_m: float
    z_cg_m: float
    cg_h: float
    Ixx_kg_m2: float
    Iyy_kg_m2: float
    Izz_kg_m2: float
    Ixz_kg_m2: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class _MassItem:
    kind: str  # "pointmass" | "tank"
    index: int
    name: str
    capacity_kg: float  # math.inf for point masses
    role: str  # "ballast" | "payload" | "both"

    def props(self) -> tuple[str, str]:
        if self.kind == "pointmass":
            return (f"inertia/pointmass-weight-lbs[{self.index}]", f"inertia/pointmass-location-X-inches[{self.index}]")
        return (f"propulsion/tank[{self.index}]/contents-lbs", f"propulsion/tank[{self.index}]/x-position")


#: the angle-of-attack properties whose table breakpoints :func:`alpha_breakpoints_rad` collects,
#: and their unit's factor to radians (an α offset by an incidence, such as ``aero/alpha-wing-rad``,
#: is not one of them: its breakpoints are not the aircraft's α)
_ALPHA_VARS = {"aero/alpha-rad": 1.0, "aero/alpha-deg": math.pi / 180.0}
#: breakpoints closer than this [rad] are one (tables that tabulate the same degrees to different
#: digits, 0.0872664 and 0.087266463 rad): a facet narrower is no facet
ALPHA_BREAKPOINT_MERGE_RAD = 1e-6


def _numbers(tokens) -> list[float]:
    out = []
    for tok in tokens:
        try:
            out.append(float(tok))
        except ValueError:
            pass
    return out


def alpha_breakpoints_rad(aerodynamics: ET.Element | None) -> tuple[float, ...]:
    """The angles of attack [rad] at which the tables of an ``<aerodynamics>`` element break.

    Every ``<table>`` with ``aero/alpha-rad`` or ``aero/alpha-deg`` as one of its independent
    variables (row, column, or a 3-D table's ``breakPoint`` lookup) is linearly interpolated
    between its breakpoints, so the aircraft's derivatives are constant between two of them (one
    *facet*) and jump at each: a linearisation is the slope of the facet it is taken on. Sorted,
    those closer than :data:`ALPHA_BREAKPOINT_MERGE_RAD` merged; ``()`` when no table is indexed by
    α (or the aerodynamics are in another file, which is not read).
    """
    if aerodynamics is None:
        return ()
    points: list[float] = []
    for table in aerodynamics.iter("table"):
        ivs = table.findall("independentVar")
        datas = table.findall("tableData")
        if not datas:
            continue
        lookups = {iv.get("lookup", "row").strip(): (iv.text or "").strip() for iv in ivs}
        for lookup, name in lookups.items():
            if name not in _ALPHA_VARS:
                continue
            factor = _ALPHA_VARS[name]
            if lookup == "table":
                vals = _numbers(d.get("breakPoint", "") for d in datas)
            else:
                vals = []
                for data in datas:
                    lines = [ln.split() for ln in (data.text or "").strip().splitlines() if ln.split()]
                    if not lines:
                        continue
                    if lookup == "column":
                        vals += _numbers(lines[0])
                    elif len(ivs) > 1:      # a 2-D (or 3-D) table: its first line holds the column breakpoints
                        vals += _numbers(ln[0] for ln in lines[1:])
                    else:
                        vals += _numbers(ln[0] for ln in lines)
            points += [v * factor for v in vals]
    out: list[float] = []
    for b in sorted(points):
        if not out or b - out[-1] > ALPHA_BREAKPOINT_MERGE_RAD:
            out.append(b)
    return tuple(out)


def _parse_xml(xml_path: Path) -> dict:
    """What the lab needs from an aircraft XML that JSBSim does not expose as properties."""
    tree = ET.parse(xml_path)
    root = tree.getroot()
    xs = []
    for loc in root.iter("location"):
        x = loc.find("x")
        if x is None or x.text is None:
            continue
        try:
            xs.append(float(x.text) * _LENGTH_TO_M.get(loc.get("unit", "IN").upper(), U.IN_TO_M))
        except ValueError:
            pass
    pointmasses = []
    mb = root.find("mass_balance")
    if mb is not None:
        for i, pm in enumerate(mb.findall("pointmass")):
            pointmasses.append(pm.get("name", f"pointmass{i}"))
    tanks = []
    drains: dict[int, float] = {}
    prop = root.find("propulsion")
    engines = []
    if prop is not None:
        for t in prop.findall("tank"):
            dl = t.find("drain_location")
            if dl is not None and dl.find("x") is not None:
                drains[len(tanks)] = float(dl.find("x").text) * _LENGTH_TO_M.get(dl.get("unit", "IN").upper(), U.IN_TO_M)
            cap = t.find("capacity")
            cap_kg = math.inf
            if cap is not None and cap.text:
                cap_kg = float(cap.text) * _MASS_TO_KG.get(cap.get("unit", "LBS").upper(), U.LB_TO_KG)
            tanks.append((t.get("type", "FUEL"), cap_kg))
        for e in prop.findall("engine"):
            th = e.find("thruster")
            engines.append({"file": e.get("file", ""), "thruster": th.get("file", "") if th is not None else ""})
    retractable = any((c.findtext("retractable") or "").strip() in ("1", "true")
                      for c in root.iter("contact"))
    return {"x_extent_m": (min(xs), max(xs)) if xs else (0.0, 0.0), "pointmasses": pointmasses,
            "retractable_gear": retractable,
            "alpha_breakpoints_rad": alpha_breakpoints_rad(root.find("aerodynamics")),
            "tanks": tanks, "tank_drain_x_m": drains, "engines": engines}


def _engine_type(root: Path, aircraft_dir: Path, file: str) -> str:
    for cand in (aircraft_dir / "Engines" / f"{file}.xml", root / "engine" / f"{file}.xml"):
        if cand.is_file():
            tag = ET.parse(cand).getroot().tag
            return tag.replace("_engine", "")
    return "unknown"


def check_sim_rate_hz(hz, what: str = "the simulation rate") -> None:
    """Refuse a JSBSim rate that is not a whole number of steps per second in 20 .. 4800 Hz.

    Raises
    ------
    FlightConditionError
        Naming ``what`` was asked and what it must be.
    """
    if not (isinstance(hz, (int, float)) and math.isfinite(hz) and 20 <= hz <= 4800 and float(hz).is_integer()):
        raise FlightConditionError(f"{what} must be a whole number of steps per second between 20 and 4800 Hz, "
                                   f"got {hz!r}")


class Aircraft:
    """A loaded JSBSim aircraft: the simulator instance plus what the lab knows about it.

    Use :meth:`load`. The underlying ``jsbsim.FGFDMExec`` is :attr:`fdm`; :meth:`reload` rebuilds it
    (e.g. after a failed trim left NaNs) and re-applies the loading.

    Parameters are SI throughout; JSBSim's imperial properties are converted here.
    """

    def __init__(self, info: AircraftInfo):
        self.info = info
        self.name = info.name
        self._root = jsbsim_io.lab_root() if info.source == "lab" else jsbsim_io.shipped_root()
        self.meta = _lab_meta(info.xml_path.parent) if info.source == "lab" else {}
        self.fleet_entry = _fleet().get(self.name, {}) if info.source == "jsbsim" else {}
        self._xml = _parse_xml(info.xml_path)
        self.engine_types = [_engine_type(self._root, info.xml_path.parent, e["file"]) for e in self._xml["engines"]]
        self._loading: dict[str, float | None] = {"weight_kg": None, "cg_h": None}
        self._settings: dict[str, float] = {}
        self._sim_dt_s: float | None = None
        self.fdm = None
        self._build()
        self.geometry = self._read_geometry()
        self._items = self._mass_items()
        self._drain_x_m = {i: self.fdm[f"propulsion/tank[{i}]/x-position"] * U.IN_TO_M
                           for i in range(len(self._xml["tanks"]))}
        for i, dx in self._xml["tank_drain_x_m"].items():
            self._drain_x_m[i] = dx

    # ------------------------------------------------------------------ loading
    @classmethod
    def load(cls, name: str) -> "Aircraft":
        """Load an aircraft by name (lab root first, then the shipped fleet).

        Raises
        ------
        UnknownAircraftError, AircraftLoadError
        """
        return cls(find_aircraft(name))

    def _build(self) -> None:
        aircraft_path = self.info.xml_path.parent.parent
        self.fdm = jsbsim_io.new_exec(self._root, self.name, aircraft_path=aircraft_path, dt_s=self._sim_dt_s)
        self._pm = self.fdm.get_property_manager()
        for prop, value in self.fleet_entry.get("set", {}).items():
            self.fdm[prop] = value
        for prop, value in self.meta.get("set", {}).items():
            self.fdm[prop] = value
        try:
            self.fdm.run_ic()
        except Exception as exc:        # jsbsim's BaseError (e.g. a property its FCS names but no system makes)
            from ..errors import AircraftLoadError

            raise AircraftLoadError(
                f"JSBSim loaded {self.name} but could not initialise it: {str(exc).strip() or type(exc).__name__} "
                "(a defect of the aircraft's own XML in the JSBSim 1.3.3 fleet). Choose another aircraft "
                "(flightlab aircraft lists the fleet)") from None

    def configure(self, **settings: float) -> None:
        """Set model switches by property name (``configure(**{"aero/power-effects-on": 0})``);
        kept across :meth:`reload`. Unknown properties are refused (JSBSim would create them)."""
        for prop, value in settings.items():
            self.node(prop)  # raises KeyError for an unknown property
            self.fdm[prop] = float(value)
            self._settings[prop] = float(value)

    @property
    def sim_rate_hz(self) -> float:
        """The simulation rate [Hz] (JSBSim's default is 120 Hz)."""
        return 1.0 / self.fdm.get_delta_t()

    def set_sim_rate(self, hz: float) -> None:
        """Run JSBSim at ``hz`` steps per second from now on (kept across :meth:`reload`).

        The simulator is rebuilt (:meth:`reload`: the flight-control filters take the step when
        they are built), so trim again afterwards. JSBSim integrates the body rates and the
        attitude with rectangular Euler, an error of first order in λ·dt
        (:mod:`lab.flight.linearise`): at the default 120 Hz the c172p's short period flies 2 %
        faster and 0.012 less damped than its continuous equations, at 480 Hz 0.5 % and 0.003.

        Raises
        ------
        FlightConditionError
            For a rate that is not a whole number of steps per second between 20 and 4800 Hz.
        """
        check_sim_rate_hz(hz, "the simulation rate")
        dt = 1.0 / float(hz)
        self._sim_dt_s = dt
        if abs(self.fdm.get_delta_t() - dt) > 1e-12:
            self.reload()

    def reload(self) -> None:
        """Rebuild the simulator (fresh ``FGFDMExec``) and re-apply the settings and the loading."""
        self._build()
        for prop, value in self._settings.items():
            self.fdm[prop] = value
        wt, h = self._loading["weight_kg"], self._loading["cg_h"]
        if wt is not None or h is not None:
            self.set_loading(weight_kg=wt, cg_h=h)

    def has(self, prop: str) -> bool:
        """Whether the simulator has property ``prop``."""
        return self._pm.hasNode(prop)

    def node(self, prop: str):
        """The JSBSim property node (fast get/set) of an existing property.

        Raises
        ------
        KeyError
            When the property does not exist (JSBSim would silently create it on write).
        """
        if not self._pm.hasNode(prop):
            raise KeyError(f"aircraft {self.name!r} has no property {prop!r}")
        return self._pm.get_node(prop)

    @property
    def engine_count(self) -> int:
        return self.fdm.get_propulsion().get_num_engines()

    @property
    def is_lab_model(self) -> bool:
        return self.info.source == "lab"

    @property
    def retractable_gear(self) -> bool:
        """Whether any landing-gear contact is retractable (fixed gear stays down whatever is asked)."""
        return self._xml["retractable_gear"]

    @property
    def alpha_breakpoints_rad(self) -> tuple[float, ...]:
        """The angles of attack [rad] where the aerodynamic tables break (:func:`alpha_breakpoints_rad`)."""
        return self._xml["alpha_breakpoints_rad"]

    @property
    def has_stick_force(self) -> bool:
        return self.has("fcs/stick-force-N")

    @property
    def cockpit_controller(self) -> dict:
        """What MIL-F-8785C's manoeuvring-force limits need of the cockpit (``lab.toml``
        ``[flying_qualities]``): ``controller`` ("wheel" or "centerstick"), ``limit_load_factor_g`` and
        its source; empty for an aircraft that does not say (the stock fleet models no stick force)."""
        return dict(self.meta.get("flying_qualities", {}))

    @property
    def max_mach(self) -> tuple[float, str] | None:
        """The Mach number beyond which the model's aerodynamics are not valid (``lab.toml``
        ``[envelope] max_mach`` and its reason), or ``None`` where the aircraft does not say."""
        env = self.meta.get("envelope", {})
        if "max_mach" not in env:
            return None
        return float(env["max_mach"]), str(env.get("reason", "the model's stated envelope"))

    @property
    def has_tab(self) -> bool:
        return self.has("fcs/tab-cmd-rad")

    @property
    def yaw_damper(self) -> bool:
        return bool(self.fleet_entry.get("yaw_damper", self.meta.get("yaw_damper", False)))

    # ------------------------------------------------------------------ geometry
    def _read_geometry(self) -> Geometry:
        f = self.fdm
        S = f["metrics/Sw-sqft"] * U.FT_TO_M**2
        b = f["metrics/bw-ft"] * U.FT_TO_M
        c = f["metrics/cbarw-ft"] * U.FT_TO_M
        x_rp = f["metrics/aero-rp-x-in"] * U.IN_TO_M
        ref = self.meta.get("reference", {})
        if "x_lemac_m" in ref:
            x_le = float(ref["x_lemac_m"])
            how = ref.get("h_reference", "h from the leading edge of the mean aerodynamic chord (lab model, exact)")
        else:
            x_le = x_rp - 0.25 * c
            how = "h = 0.25 + (x_cg - x_AERORP)/cbar: AERORP taken as the quarter-chord point (stock JSBSim aircraft)"
        ext = tuple(self.meta.get("mass_balance", {}).get("station_range_m", self._xml["x_extent_m"]))
        return Geometry(S, b, c, x_rp, x_le, how, (float(ext[0]), float(ext[1])))

    # ------------------------------------------------------------------ mass & balance
    def _mass_items(self) -> list[_MassItem]:
        mbmeta = self.meta.get("mass_balance", {})
        items: list[_MassItem] = []
        if mbmeta:
            for role in ("ballast", "payload"):
                for spec in mbmeta.get(role, []):
                    if "pointmass" in spec:
                        i = int(spec["pointmass"])
                        items.append(_MassItem("pointmass", i, self._xml["pointmasses"][i], math.inf, role))
                    else:
                        i = int(spec["tank"])
                        items.append(_MassItem("tank", i, f"tank{i}", self._xml["tanks"][i][1], role))
            return items
        if self._xml["pointmasses"]:
            return [_MassItem("pointmass", i, n, math.inf, "both") for i, n in enumerate(self._xml["pointmasses"])]
        return [_MassItem("tank", i, f"tank{i} ({t})", cap, "both") for i, (t, cap) in enumerate(self._xml["tanks"])]

    def _item_state(self, it: _MassItem) -> tuple[float, float]:
        """(mass [kg], effective x [m]) of a mass item.

        A JSBSim tank's fuel cg slides from its drain location to its location as it fills
        (FGTank: x = x_drain + (x_tank − x_drain)·contents/capacity); the effective x is that.
        """
        wp, xp = it.props()
        m = self.fdm[wp] * U.LB_TO_KG
        x = self.fdm[xp] * U.IN_TO_M
        if it.kind == "tank" and math.isfinite(it.capacity_kg) and it.capacity_kg > 0:
            d = self._drain_x_m[it.index]
            x = d + (x - d) * m / it.capacity_kg
        return m, x

    def _set_item(self, it: _MassItem, mass_kg: float | None = None, x_m: float | None = None) -> None:
        """Set a mass item's mass [kg] and/or effective x [m] (see :meth:`_item_state`)."""
        wp, xp = it.props()
        if mass_kg is not None:
            self.fdm[wp] = mass_kg * U.KG_TO_LB
        if x_m is not None:
            if it.kind == "tank" and math.isfinite(it.capacity_kg) and it.capacity_kg > 0:
                m = self.fdm[wp] * U.LB_TO_KG
                if m <= 0:
                    return
                d = self._drain_x_m[it.index]
                x_m = d + (x_m - d) * it.capacity_kg / m
            self.fdm[xp] = x_m / U.IN_TO_M

    def mass_properties(self) -> MassProperties:
        """Mass, weight, cg and inertia at the current loading [SI] (after the next ``run_ic``)."""
        f = self.fdm
        m = f["inertia/mass-slugs"] * U.SLUG_TO_KG
        x = f["inertia/cg-x-in"] * U.IN_TO_M
        k = U.SLUG_FT2_TO_KG_M2
        return MassProperties(
            mass_kg=m, weight_N=f["inertia/weight-lbs"] * U.LBF_TO_N, x_cg_m=x,
            y_cg_m=f["inertia/cg-y-in"] * U.IN_TO_M, z_cg_m=f["inertia/cg-z-in"] * U.IN_TO_M,
            cg_h=self.geometry.h_of_x(x), Ixx_kg_m2=f["inertia/ixx-slugs_ft2"] * k,
            Iyy_kg_m2=f["inertia/iyy-slugs_ft2"] * k, Izz_kg_m2=f["inertia/izz-slugs_ft2"] * k,
            Ixz_kg_m2=f["inertia/ixz-slugs_ft2"] * k,
        )

    def _refresh_mass(self) -> None:
        """Let JSBSim recompute mass properties (they update on the next run/run_ic)."""
        self.fdm.run_ic()

    @property
    def _weight_items(self) -> list[_MassItem]:
        return [it for it in self._items if it.role in ("payload", "both")]

    @property
    def _ballast_items(self) -> list[_MassItem]:
        return [it for it in self._items if it.role in ("ballast", "both")]

    def loading_ranges(self, weight_kg: float | None = None) -> dict:
        """Reachable mass range [kg] and, at ``weight_kg`` (default: current), reachable cg range [h]."""
        self._refresh_mass()
        mp = self.mass_properties()
        fixed = mp.mass_kg - sum(self._item_state(it)[0] for it in self._weight_items)
        cap = self._payload_capacity_kg(fixed)
        W = mp.mass_kg if weight_kg is None else float(weight_kg)
        return {"weight_kg": (fixed, fixed + cap), "cg_h": self._cg_range(self._balance(W))}

    def _payload_capacity_kg(self, fixed_kg: float) -> float:
        """What the weight items can carry [kg]: tank capacities, capped by a lab model's maximum mass."""
        cap = sum(it.capacity_kg for it in self._weight_items)
        max_kg = self.meta.get("mass_balance", {}).get("max_mass_kg")
        return cap if max_kg is None else min(cap, float(max_kg) - fixed_kg)

    def _plan_weight(self, W_kg: float) -> dict[int, float]:
        """Masses of the weight-carrying items that give total mass ``W_kg`` (uniform scaling)."""
        mp = self.mass_properties()
        w_items = self._weight_items
        if not w_items:
            if abs(W_kg - mp.mass_kg) > 1e-6 * mp.mass_kg:
                raise WeightOutOfRangeError(
                    f"cannot set {self.name} to {W_kg:.1f} kg: the aircraft has no point masses or tanks to load "
                    f"(its mass is fixed at {mp.mass_kg:.1f} kg). Leave the weight unset.")
            return {}
        cur = {id(it): self._item_state(it)[0] for it in w_items}
        m_w = sum(cur.values())
        fixed = mp.mass_kg - m_w
        cap = self._payload_capacity_kg(fixed)
        need = W_kg - fixed
        if need < -1e-9 or need > cap + 1e-9:
            raise WeightOutOfRangeError(
                f"cannot load {self.name} to {W_kg:.1f} kg: with its {'/'.join(it.name for it in w_items)} the "
                + (f"reachable mass is {fixed:.1f} to {fixed + cap:.1f} kg. Choose a mass in that range."
                   if math.isfinite(cap) else
                   f"reachable mass is at least {fixed:.1f} kg (the model sets no maximum: its point masses take any "
                   "load, and a mass the wing cannot lift fails as a trim below the stall)."))
        # fill proportionally to the current contents (or equally if all are empty), tanks capped
        plan = {}
        remaining = need
        active = list(w_items)
        while active:
            base = {id(it): (cur[id(it)] if m_w > 0 else 1.0) for it in active}
            tot = sum(base.values()) or 1.0
            over = []
            for it in active:
                share = remaining * base[id(it)] / tot
                if share > it.capacity_kg:
                    over.append(it)
                plan[id(it)] = min(share, it.capacity_kg)
            if not over:
                break
            for it in over:
                remaining -= it.capacity_kg
                active.remove(it)
        return plan

    def _balance(self, W_kg: float) -> dict:
        """The loading at total mass ``W_kg`` before the ballast moves.

        Returns the weight plan (item masses [kg]), the total mass [kg], the moment about the datum of
        everything but the ballast [kg m], and the ballast mass [kg].
        """
        mp = self.mass_properties()
        plan = self._plan_weight(W_kg)
        state = {id(it): self._item_state(it) for it in self._items}
        mass = mp.mass_kg + sum(plan.get(k, m) - m for k, (m, _) in state.items())
        moment = mp.mass_kg * mp.x_cg_m + sum((plan.get(k, m) - m) * x for k, (m, x) in state.items())
        ballast = [(plan.get(id(it), state[id(it)][0]), state[id(it)][1]) for it in self._ballast_items]
        m_b = sum(m for m, _ in ballast)
        return {"plan": plan, "mass_kg": mass, "rest_moment_kg_m": moment - sum(m * x for m, x in ballast),
                "ballast_kg": m_b}

    def _cg_range(self, bal: dict) -> tuple[float, float]:
        """Reachable h with all ballast at the fore and at the aft station limit."""
        g = self.geometry
        h = [g.h_of_x((bal["rest_moment_kg_m"] + bal["ballast_kg"] * x) / bal["mass_kg"]) for x in g.x_extent_m]
        return min(h), max(h)

    def set_loading(self, *, weight_kg: float | None = None, cg_h: float | None = None) -> MassProperties:
        """Set total mass and/or cg position h by really moving mass (ballast point masses or fuel).

        Parameters
        ----------
        weight_kg : float, optional
            Total mass [kg] (the CLI's ``--weight-kg``). Payload items (stock aircraft: all point masses,
            or the fuel tanks when there are none) are scaled to reach it.
        cg_h : float, optional
            cg as a fraction of c̄ [-]; the ballast items move together to the station that gives it,
            within the aircraft's station range (``geometry.x_extent_m``).

        Raises
        ------
        WeightOutOfRangeError, CgOutOfRangeError
            Saying the reachable range.
        """
        self._refresh_mass()
        mp = self.mass_properties()
        W = mp.mass_kg if weight_kg is None else float(weight_kg)
        if not (W > 0 and math.isfinite(W)):
            raise WeightOutOfRangeError(f"weight must be a positive number of kg, got {weight_kg!r}")
        bal = self._balance(W)
        plan = bal["plan"]
        x_b = None
        if cg_h is not None:
            if not math.isfinite(cg_h):
                raise CgOutOfRangeError(f"cg h must be a finite fraction of the mean chord, got {cg_h!r}")
            lo, hi = self._cg_range(bal)
            if not (lo - 1e-9 <= cg_h <= hi + 1e-9) or bal["ballast_kg"] <= 0:
                raise CgOutOfRangeError(
                    f"cg h = {cg_h:.3f} is outside what {self.name} can reach at {W:.0f} kg by moving its "
                    f"{'/'.join(it.name for it in self._ballast_items) or 'ballast (it has none)'}: "
                    f"reachable h = {lo:.3f} to {hi:.3f} (c̄ = {self.geometry.cbar_m:.3f} m; "
                    f"{self.geometry.h_reference}). Choose a cg in that range"
                    + (f" (h is a fraction of c̄: {cg_h:g} % MAC is h = {cg_h / 100:.3f})." if 1.5 < cg_h <= 150
                       else "."))
            # the common ballast station that puts the cg at h
            x_b = (self.geometry.x_of_h(cg_h) * bal["mass_kg"] - bal["rest_moment_kg_m"]) / bal["ballast_kg"]
        for it in self._items:
            m = plan.get(id(it))
            moves = x_b is not None and it.role in ("ballast", "both")
            if m is not None or moves:
                self._set_item(it, mass_kg=m, x_m=x_b if moves else None)
        self._loading = {"weight_kg": weight_kg if weight_kg is not None else self._loading["weight_kg"],
                         "cg_h": cg_h if cg_h is not None else self._loading["cg_h"]}
        self._refresh_mass()
        mp = self.mass_properties()
        if cg_h is not None and abs(mp.cg_h - cg_h) > 1e-6:
            raise CgOutOfRangeError(f"internal: cg reached h = {mp.cg_h:.6f}, asked {cg_h:.6f}")
        return mp

    def describe(self) -> dict:
        """Name, source, geometry, mass properties and engines as a JSON-able dict [SI]."""
        g = self.geometry
        return {
            "aircraft": self.name, "source": self.info.source, "description": self.info.description,
            "S_m2": g.S_m2, "b_m": g.b_m, "cbar_m": g.cbar_m, "x_aerorp_m": g.x_aerorp_m,
            "x_lemac_m": g.x_lemac_m, "h_reference": g.h_reference, "engines": self.engine_types,
            **self.mass_properties().to_dict(),
        }

    def __repr__(self) -> str:
        return f"Aircraft({self.name!r}, source={self.info.source!r})"
