#!/usr/bin/env python3
"""Writes the shipped case library (cases/paper, cases/standards, cases/studies, cases/collision) from a few templates,
so that the cases differ only where the study says. Run from the repository root; commit the output."""
import copy
import json
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

BASE = {
    "schema": "crashsim-case/1",
    "name": "",
    "description": "",
    "simulation": {"duration_s": 8.0, "dt_s": 0.002, "output_hz": 100, "stop_at_rest": True},
    "vehicle": {"preset": "compact_car"},
    "road": {"generator": "straight", "length_m": 120, "width_m": 7.0, "node_spacing_m": 0.5,
             "surface": "dry_asphalt", "shoulders": {"width_m": 1.5, "surface": "gravel"}},
    "initial": {"x_m": 5, "y_m": -1.75, "heading_deg": 0, "speed_kmh": 60},
    "driver": {"brake": [{"t_s": 0.3, "pedal_force_N": 0}, {"t_s": 0.5, "pedal_force_N": 600}]},
    "brakes": {"abs": False, "braked_wheels": "all"},
}


def case(name, description, **changes):
    c = copy.deepcopy(BASE)
    c["name"], c["description"] = name, description
    for path, value in changes.items():
        node = c
        keys = path.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        if value is None:
            node.pop(keys[-1], None)
        else:
            node[keys[-1]] = value
    return c


def write(rel, c):
    path = os.path.join(ROOT, "cases", rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(c, f, indent=2)
        f.write("\n")


NO_BRAKE = {"brake": [{"t_s": 0.0, "pedal_force_N": 0}]}

# ---- paper, section 6 ----
write("paper/fig09a_dry_all_wheels.json", case(
    "Fig 9a: 60 km/h, dry asphalt, all wheels braked",
    "Reproduces Fig 9a: braking all four wheels hard (no ABS) from 60 km/h on dry asphalt. The wheels lock and the "
    "car slides straight to rest in about v^2/(2 mu_slide g) = 18.9 m after lock-up."))
for axle, words in (("front", "front wheels only: the locked front axle keeps the car straight"),
                    ("rear", "rear wheels only: the locked rear axle cannot hold the car's line, and the 2 % "
                             "crossfall is enough to swing the rear round")):
    write(f"paper/fig09b_{axle}_only.json", case(
        f"Fig 9b: 60 km/h, dry asphalt, {axle} wheels braked",
        f"Reproduces Fig 9b: braking the {words}. The road has a 2 % crossfall falling to the right, the small "
        "disturbance every real road has. Beyond the shoulders a grass verge, where the spinning car may end up.",
        brakes__braked_wheels=axle, road__crossfall_pct=-2.0, road__off_road={"surface": "grass"}))
write("paper/fig09c_slippery_section.json", case(
    "Fig 9c: 60 km/h, slippery section under the left wheels, all wheels braked",
    "Reproduces Fig 9c: all wheels braked (no ABS) while the left wheels run onto an icy section from x = 15 m to "
    "45 m. The braking force differs from side to side, the car yaws towards the grippier side and the stop "
    "lengthens.",
    road__patches=[{"surface": "ice", "polygon_m": [[15, -1.75], [45, -1.75], [45, 0.5], [15, 0.5]]}]))
for v in (10, 20, 40, 60):
    write(f"paper/fig10_11_bump_{v}kmh.json", case(
        f"Figs 10 and 11: speed bump at {v} km/h",
        f"Reproduces Figs 10 and 11: the car crosses a 75 mm x 0.9 m circular speed bump ('sleeping policeman') at "
        f"x = 30 m at a steady {v} km/h. Plot the wheel bottom-node heights zc and the normal reactions fz against "
        "x: at speed the wheels leave the ground after the bump (fz = 0) and land with a peak reaction.",
        simulation={"duration_s": round(40.0 / (v / 3.6), 2), "dt_s": 0.0002, "output_hz": 1000,
                    "stop_at_rest": False},
        road__length_m=80, road__bumps=[{"x_m": 30, "length_m": 0.9, "height_m": 0.075, "profile": "circular"}],
        initial__x_m=10, initial__speed_kmh=v, driver=NO_BRAKE))
for tag, surface, words in (("a", "dry_asphalt", "dry"), ("b", "wet_asphalt", "wet")):
    write(f"paper/fig12{tag}_guardrail_{words}.json", case(
        f"Fig 12{tag}: guardrail impact at 60 km/h and 10 degrees, {words} asphalt",
        f"Reproduces Fig 12{tag}: the car leaves its lane at 10 degrees and strikes the reinforced-concrete parapet "
        f"(Fig 7) at 60 km/h on {words} asphalt; the rail redirects it. The driver brakes 0.5 s after the impact.",
        simulation__duration_s=6.0, simulation__dt_s=0.001, road__surface=surface,
        guardrails=[{"type": "concrete_parapet", "nodes_m": [[0, 5.0, 0], [120, 5.0, 0]]}],
        initial__heading_deg=10,
        driver={"brake": [{"t_s": 2.4, "pedal_force_N": 0}, {"t_s": 2.6, "pedal_force_N": 400}]},
        brakes__abs=True))
write("paper/fig13_14_abs_pipeline.json", case(
    "Figs 13 and 14: ABS braking, pipeline pressure and velocity, braking force",
    "Reproduces Figs 13 and 14: a full ABS stop from 60 km/h on dry asphalt. Plot the fluid pressure and velocity at "
    "the pipeline point next to the ABS valve (the paper's point (2, 1)) and the braking force of each wheel.",
    simulation__output_hz=1000, simulation__dt_s=0.0005, brakes__abs=True))
for tag, surface, words in (("a", "dry_asphalt", "dry"), ("b", "wet_asphalt", "wet")):
    write(f"paper/fig15{tag}_abs_{words}.json", case(
        f"Fig 15{tag}: ABS braking from 60 km/h, {words} asphalt",
        f"Reproduces Fig 15{tag}: an ABS stop from 60 km/h on {words} asphalt. Plot vehicle speed, wheel angular "
        "velocity, tyre slip and tyre friction against time: the ABS cycles the pressure, the slip stays near the "
        "friction peak and the wheels never lock above walking speed.",
        simulation__output_hz=500, road__surface=surface, brakes__abs=True))

# ---- standards ----
for code, preset in (("TB11", "compact_car"), ("TB21", "mid_sedan"), ("TB32", "mid_sedan")):
    write(f"standards/{code.lower()}_concrete_parapet.json", case(
        f"EN 1317-2 {code} into a concrete parapet",
        f"EN 1317-2 test {code} (vehicle mass, impact speed and angle from the standard's table, set by \"test\") "
        "against a rigid reinforced-concrete parapet. summary.json gives ASI, THIV, PHD, the severity class and "
        "whether the exit path stays in the exit box.",
        test=code, simulation__duration_s=3.0, simulation__output_hz=1000, simulation__dt_s=0.0005,
        vehicle={"preset": preset}, road__length_m=150, road__off_road={"surface": "grass"},
        guardrails=[{"type": "concrete_parapet", "nodes_m": [[0, 5.0, 0], [150, 5.0, 0]]}],
        initial={"x_m": 20, "y_m": 1.0}, driver=NO_BRAKE, brakes={"abs": True}))
write("standards/r13h_100kmh_stop.json", case(
    "UN R13-H type-0 style stop from 100 km/h",
    "A UN Regulation 13-H type-0 style test: laden car, engine disconnected, full ABS stop from 100 km/h with a "
    "pedal force within the regulation's 65-500 N. The regulation asks for a stopping distance of at most "
    "0.1 v + 0.0060 v^2 = 70 m (v in km/h) and a mean fully developed deceleration of at least 6.43 m/s^2.",
    simulation__duration_s=8.0, road__length_m=200, initial__speed_kmh=100,
    driver={"brake": [{"t_s": 0.2, "pedal_force_N": 0}, {"t_s": 0.4, "pedal_force_N": 500}]},
    brakes__abs=True))

# ---- studies ----
for v in (50, 70, 90):
    write(f"studies/curve_ice_patch_{v}kmh.json", case(
        f"Curve with an ice patch at {v} km/h",
        f"A 150 m radius left-hand curve with an icy stretch in the driving lane; the driver follows the right-hand "
        f"lane at a steady {v} km/h (speed holding on the throttle, preview steering) and does not brake. On the ice "
        "the tyres lose their grip: compare the three speeds: does the car stay on the carriageway, and from which "
        "speed does it start to leave it?",
        simulation__duration_s=8.0, simulation__stop_at_rest=False,
        road={"generator": "sections", "width_m": 7.0, "node_spacing_m": 0.5, "surface": "dry_asphalt",
              "shoulders": {"width_m": 1.5, "surface": "grass"}, "off_road": {"surface": "grass"},
              "sections": [{"type": "straight", "length_m": 40},
                           {"type": "arc", "length_m": 160, "radius_m": 150, "direction": "left"},
                           {"type": "straight", "length_m": 40}],
              "patches": [{"surface": "ice", "polygon_m": [[60, -3.5], [60, 0], [90, 0], [90, -3.5]]}]},
        driver={"speed_kmh": [{"t_s": 0, "speed_kmh": v}], "path": {"lane": "right"}},
        initial={"x_m": 5, "y_m": -1.75, "heading_deg": 0, "speed_kmh": v}))
write("studies/reaction_hazard_80kmh.json", case(
    "Reaction to a hazard at 80 km/h",
    "The driver holds 80 km/h in the right-hand lane; a hazard appears when the car reaches x = 60 m. After a "
    "perception-reaction time of 1.5 s (a surprise event, Green 2000) the driver brakes hard (600 N within 0.2 s, "
    "ABS). The events reaction_start and action_start mark where the hazard was seen and where the foot reached the "
    "pedal: the distance between them is v t = 33 m, travelled before any braking.",
    simulation__duration_s=10.0, vehicle={"preset": "mid_sedan"}, road__length_m=200,
    initial={"x_m": 5, "y_m": -1.75, "heading_deg": 0, "speed_kmh": 80},
    driver={"speed_kmh": [{"t_s": 0, "speed_kmh": 80}], "path": {"lane": "right"},
            "reaction": {"trigger": {"x_m": 60}, "reaction_time_s": 1.5,
                         "brake": [{"t_s": 0, "pedal_force_N": 0}, {"t_s": 0.2, "pedal_force_N": 600}]}},
    brakes__abs=True))
# ISO 3888-2 obstacle avoidance (docs/driver.md, "ISO 3888-2 track"; the same track and line as tests/test_driver.cpp)
# for the mid_sedan (1.8 m wide). The cones are drawn as 0.3 m squares of gravel outside the limits, their bases
# tangent to them: a wheel can reach one only after the body has struck the cone.
def iso3888_2(width_m, start_m):
    b1, b3, b5 = 1.1 * width_m + 0.25, width_m + 1.0, min(3.0, 1.3 * width_m + 0.25)
    lanes = [(0, 12, 0, b1), (25.5, 36.5, b1 + 1.0, b1 + 1.0 + b3), (49, 61, 0, b5)]
    cones = []
    for x0, x1, ya, yb in lanes:
        for k in range(5):
            x = start_m + x0 + (x1 - x0) * k / 4
            for y, out in ((ya, -0.15), (yb, 0.15)):
                c = y + out
                cones.append({"surface": "gravel", "polygon_m": [[x - 0.15, c - 0.15], [x + 0.15, c - 0.15],
                                                                 [x + 0.15, c + 0.15], [x - 0.15, c + 0.15]]})
    y1, y3, y5 = 0.5 * b1, b1 + 1.0 + 0.5 * b3, 0.5 * b5
    A, l = 0.9 * 9.81 / (60 / 3.6) ** 2, 10.0

    def step(x, xa, ya, yb):
        D, sign, t = abs(yb - ya), 1.0 if yb > ya else -1.0, x - xa
        l0 = D / (A * l) - l
        rise = (0.0 if t <= 0 else 0.5 * A * t * t if t < l else 0.5 * A * l * l + A * l * (t - l) if t < l + l0
                else D - 0.5 * A * (2 * l + l0 - t) ** 2 if t < 2 * l + l0 else D)
        return ya + sign * rise

    line = [[round(start_m + x, 6), round(step(x, 9.3, y1, y3) + step(x, 32, y3, y5) - y3, 6)]
            for x in [i * 0.5 - start_m for i in range(int(2 * (start_m + 70)) + 1)]]
    line.append([start_m + 120, y5])
    return cones, line, y1


ISO_CONES, ISO_LINE, ISO_Y1 = iso3888_2(1.8, 30.0)
write("standards/iso3888_2_60kmh.json", case(
    "ISO 3888-2 obstacle avoidance at 60 km/h",
    "The ISO 3888-2 severe lane change (moose test) for a 1.8 m wide sedan: lanes of 2.23, 2.8 and 2.59 m over 61 m, "
    "cones drawn as gravel squares outside the limits. The driver enters at 60 km/h, releases the throttle (engine "
    "braking in gear) and follows a line of lateral steps at 0.9 g with optimal preview steering (a planned steering "
    "sequence over 0.8 s). The body clears every cone, by 5 cm at lane 1's last left cone (docs/driver.md).",
    simulation__duration_s=6.0, simulation__stop_at_rest=False, vehicle={"preset": "mid_sedan"},
    road={"generator": "straight", "length_m": 140, "width_m": 14.0, "node_spacing_m": 0.25,
          "surface": "dry_asphalt", "patches": ISO_CONES},
    initial={"x_m": 0, "y_m": ISO_Y1, "heading_deg": 0, "speed_kmh": 60},
    driver={"throttle": [{"t_s": 0, "throttle": 0}], "path": {"points_m": ISO_LINE, "preview_time_s": 0.8}},
    brakes__abs=True, brakes__braked_wheels="all"))

# A reaction triggered by another vehicle (docs/driver.md, "Reaction"): an oncoming SUV drifts over the centre line;
# the sedan's driver reacts when its CG comes within 60 m and brakes 1.0 s later (an expected kind of hazard, Green
# 2000), half a second before the impact.
ONCOMING = {
    "schema": "crashsim-case/1",
    "name": "Reaction to an oncoming car drifting over the centre line",
    "description": "A sedan at 70 km/h in the right-hand lane; an oncoming SUV at 70 km/h drifts over the centre line "
                   "into its lane. The sedan's driver reacts when the SUV comes within 60 m (CG to CG; the event "
                   "reaction_start) and brakes hard with ABS 1.0 s later (action_start), about 0.5 s before the "
                   "impact; the SUV's driver does not react. Compare the sedan's impact speed with its 70 km/h.",
    "simulation": {"duration_s": 5.0, "dt_s": 0.001, "output_hz": 100, "stop_at_rest": True},
    "road": {"generator": "straight", "length_m": 160, "width_m": 7.0, "node_spacing_m": 0.5,
             "surface": "dry_asphalt", "shoulders": {"width_m": 1.5, "surface": "gravel"}},
    "vehicles": [
        {"name": "sedan", "vehicle": {"preset": "mid_sedan"},
         "initial": {"x_m": 5.0, "y_m": -1.75, "heading_deg": 0, "speed_kmh": 70},
         "driver": {"reaction": {"trigger": {"vehicle": "suv", "within_m": 60}, "reaction_time_s": 1.0,
                                 "brake": [{"t_s": 0, "pedal_force_N": 0}, {"t_s": 0.2, "pedal_force_N": 600}]}},
         "brakes": {"abs": True, "braked_wheels": "all"}},
        {"name": "suv", "vehicle": {"preset": "suv"},
         "initial": {"x_m": 140.0, "y_m": 1.75, "heading_deg": 180, "speed_kmh": 70},
         "driver": {"steer": [{"t_s": 0, "steering_wheel_deg": 0}, {"t_s": 0.5, "steering_wheel_deg": 15},
                              {"t_s": 1.3, "steering_wheel_deg": 0}, {"t_s": 2.0, "steering_wheel_deg": -10},
                              {"t_s": 2.6, "steering_wheel_deg": 0}]},
         "brakes": {"abs": True, "braked_wheels": "all"}}],
    "collision": {"model": "impulse", "restitution": 0.1, "contact_friction": 0.5},
}
write("studies/oncoming_drift_reaction.json", ONCOMING)

# An uncertainty study (crashsim uncertainty, docs/uncertainty.md): the reaction case on a wet road, with the
# expert's uncertain inputs drawn; lumped brake lines and a 1 m mesh keep a sample near 10 ms.
WET = {k: v for k, v in json.load(open(os.path.join(ROOT, "assets", "surfaces.json")))["surfaces"]["wet_asphalt"].items()
       if k != "source"}
write("studies/uncertain_wet_reaction_stop.json", case(
    "Uncertainty: reaction and ABS stop at 90 km/h on a wet road",
    "A car coasts at about 90 km/h (EDR: 90 km/h, sd 3 km/h) along a straight wet road; a hazard appears when it "
    "reaches x = 40 m; after a perception-reaction time (lognormal, mean 1.5 s, sd 0.4 s: surprise "
    "events, Green 2000) the driver brakes hard with ABS. The wet road's friction is known only as a range (peak "
    "0.5-0.7, sliding 0.45-0.5, Wong 2001), peak and sliding values rank-correlated 0.7. `crashsim uncertainty` "
    "gives the band of where the car stops (rest_x_m: the hazard is at 40 m) and of the stopping distance, and "
    "which input drives them: run it with -n 400 (about 15 s on two cores).",
    simulation={"duration_s": 12.0, "dt_s": 0.004, "output_hz": 50, "stop_at_rest": True},
    vehicle={"preset": "mid_sedan"}, road__length_m=250, road__node_spacing_m=1.0, road__surface="wet_road",
    surfaces={"wet_road": WET},
    initial={"x_m": 5, "y_m": -1.75, "heading_deg": 0, "speed_kmh": 90},
    driver={"reaction": {"trigger": {"x_m": 40}, "reaction_time_s": 1.5,
                         "brake": [{"t_s": 0, "pedal_force_N": 0}, {"t_s": 0.2, "pedal_force_N": 600}]}},
    brakes={"abs": True, "braked_wheels": "all", "lines": "lumped"},
    uncertain={
        "inputs": [
            {"pointer": "/initial/speed_kmh", "distribution": "normal", "mean": 90, "sd": 3, "min": 80, "max": 100,
             "source": "event data recorder, +-3 km/h (1 sd)"},
            {"pointer": "/driver/reaction/reaction_time_s", "distribution": "lognormal", "mean": 1.5, "sd": 0.4,
             "min": 0.7, "max": 3.0, "source": "Green 2000, surprise events"},
            {"pointer": "/surfaces/wet_road/mu_long_peak", "distribution": "uniform", "min": 0.5, "max": 0.7,
             "source": "Wong 2001, wet asphalt peak"},
            {"pointer": "/surfaces/wet_road/mu_long_slide", "distribution": "uniform", "min": 0.45, "max": 0.5,
             "source": "Wong 2001, wet asphalt sliding"}],
        "correlations": [
            {"between": ["/surfaces/wet_road/mu_long_peak", "/surfaces/wet_road/mu_long_slide"], "spearman": 0.7}],
        "quantiles": [0.01, 0.25, 0.75, 0.99]}))
write("studies/front_circuit_loss.json", case(
    "Loss of the front brake circuit at 80 km/h",
    "Front/rear split; the front circuit leaks to atmosphere 0.2 s before the driver brakes. Only the rear wheels "
    "brake; the stop is far longer than with both circuits.",
    initial__speed_kmh=80, road__length_m=250, simulation__duration_s=15,
    brakes={"abs": True, "split": "front_rear", "failed_circuit": "front", "failure_time_s": 0.1}))
write("studies/air_in_fluid.json", case(
    "Air in the brake fluid, ABS stop from 80 km/h",
    "Brake fluid with 3 % entrained air by volume: longer pedal travel, slower pressure rise, later and longer stop "
    "than with clean fluid.",
    initial__speed_kmh=80, road__length_m=200, brakes={"abs": True, "air_fraction": 0.03}))
for abs_on in (True, False):
    write(f"studies/split_mu_{'abs' if abs_on else 'no_abs'}.json", case(
        f"Split-mu stop from 80 km/h, {'with' if abs_on else 'without'} ABS",
        "Left wheels on ice, right wheels on dry asphalt, a full stop from 80 km/h with the steering held straight. "
        + ("With ABS (select-low on the rear axle, yaw-moment build-up delay on the front) the yaw builds up slowly "
           "enough for a driver to counter-steer; with the steering held straight the car still drifts towards the "
           "dry side and leaves the lane after about 1.3 s." if abs_on else
           "Without ABS all wheels lock and the car yaws towards the dry side."),
        initial__speed_kmh=80, road__length_m=200,
        road__patches=[{"surface": "ice", "polygon_m": [[0, -1.75], [200, -1.75], [200, 0.5], [0, 0.5]]}],
        road__off_road={"surface": "grass"}, brakes={"abs": abs_on},
        simulation__dt_s=0.00025 if abs_on else 0.002))
write("studies/surveyed_street_pothole.json", case(
    "Braking over a surveyed street with ruts and a pothole, 40 km/h",
    "The road is a surveyed surface (assets/scans/street_scan.obj, imported through assimp) with wheel ruts and a "
    "40 mm pothole at (12, -1.2) under the left wheels; the verges are grass. The car brakes with ABS from 40 km/h; "
    "the pothole shows in the left wheels' travel and normal reaction.",
    # 0.5 ms: halving 1 ms moves the final position by 8.2 % (main before issue 15: 4.7 %), halving 0.5 ms by
    # 0.022 % (the pothole hit decides which front wheel the yaw-moment delay takes for the low-mu one)
    simulation__duration_s=4.0, simulation__output_hz=500, simulation__dt_s=0.0005,
    road={"generator": "import", "surface": "dry_asphalt",
          "import": {"file": "../../assets/scans/street_scan.obj", "scale": 1.0, "up_axis": "z",
                     "offset_m": [0, 0, 0], "materials": {"asphalt": "dry_asphalt", "verge": "grass"}}},
    initial={"x_m": 3, "y_m": -1.75, "heading_deg": 0, "speed_kmh": 40},
    driver={"brake": [{"t_s": 0.6, "pedal_force_N": 0}, {"t_s": 0.8, "pedal_force_N": 500}]},
    brakes={"abs": True}))
write("studies/bump_too_fast.json", case(
    "Speed bump taken at 70 km/h",
    "A 75 mm speed bump taken at 70 km/h instead of the intended 20-30 km/h: all four wheels leave the road and "
    "the landing loads reach several times the static wheel load.",
    simulation={"duration_s": 2.5, "dt_s": 0.0002, "output_hz": 1000, "stop_at_rest": False},
    road__length_m=80, road__bumps=[{"x_m": 30, "length_m": 0.9, "height_m": 0.075, "profile": "circular"}],
    initial__x_m=10, initial__speed_kmh=70, driver=NO_BRAKE))

# ---- Reconstruction (docs/reconstruction.md): evidence as measured at a scene, unknowns to fit ----
# The evidence was taken from a run with known values (given in each description), rounded to what a scene
# survey gives and moved within its tolerance, so `crashsim reconstruct` has a truth to find.
RECON = {"simulation": {"duration_s": 8.0, "dt_s": 0.002, "output_hz": 50, "stop_at_rest": True},
         "road__node_spacing_m": 1.0,
         "driver": {"brake": [{"t_s": 0.3, "pedal_force_N": 0}, {"t_s": 0.5, "pedal_force_N": 700}]}}
def unknown(pointer, lo, hi):
    return {"pointer": pointer, "min": lo, "max": hi}


SKID_EVIDENCE = [{"kind": "rest", "label": "rest position (survey)", "x_m": 37.9, "y_m": -1.70, "heading_deg": 0.5,
                  "tolerance_m": 0.3, "tolerance_deg": 3},
                 {"kind": "mark", "label": "front-left skid mark", "wheel": "fl", "mark": "skid",
                  "points_m": [[14.1, -1.0], [26.0, -1.05], [38.7, -1.0]], "tolerance_m": 0.3}]
write("reconstruction/skid_to_rest.json", case(
    "Reconstruction: locked skid to rest, unknown speed",
    "All wheels locked (no ABS) on dry asphalt; the scene shows the front-left skid mark and the rest position. "
    "Unknown: the initial speed. Evidence from a run at 72 km/h (mark 13.96 to 38.79 m, rest at x = 37.79 m).",
    **RECON,
    evidence=SKID_EVIDENCE,
    unknowns=[unknown("/initial/speed_kmh", 30, 130)]))
write("reconstruction/skid_speed_and_brake_time.json", case(
    "Reconstruction: locked skid to rest, unknown speed and brake time",
    "The skid to rest of skid_to_rest.json with a second unknown, the moment the pedal reached full force: the "
    "mark's start fixes where the wheels locked, its length and the rest position the speed. Evidence from a run "
    "at 72 km/h, full force at 0.5 s. bench/bench_reconstruct times this case.",
    **RECON,
    evidence=SKID_EVIDENCE,
    unknowns=[unknown("/initial/speed_kmh", 30, 130),
              unknown("/driver/brake/1/t_s", 0.35, 1.5)]))
write("reconstruction/abs_stop.json", case(
    "Reconstruction: ABS stop, unknown speed",
    "An ABS stop on dry asphalt leaves no skid mark; a video fixes where braking began and the survey the rest "
    "position. Unknown: the initial speed. Evidence from a run at 85 km/h (brake-on at x = 12.12 m, rest at "
    "x = 45.73 m).",
    **RECON, brakes={"abs": True, "braked_wheels": "all"},
    evidence=[{"kind": "rest", "label": "rest position (survey)", "x_m": 45.6, "y_m": -1.72, "tolerance_m": 0.3},
              {"kind": "position", "label": "brake lights on (video)", "t_s": 0.0, "event": "brake_on",
               "x_m": 12.3, "y_m": -1.75, "tolerance_m": 0.5}],
    unknowns=[unknown("/initial/speed_kmh", 30, 150)]))
write("reconstruction/guardrail_speed_angle.json", case(
    "Reconstruction: guardrail impact, unknown speed and angle",
    "A car drifts off its lane at an angle into a concrete parapet, then brakes with ABS to rest. The scene shows "
    "the impact point on the parapet and the rest position. Unknowns: the initial speed and heading. Evidence "
    "from a run at 65 km/h and 12 degrees (impact at x = 31.75 m, rest at (55.19, 3.21) heading -7.4 degrees).",
    simulation={"duration_s": 6.0, "dt_s": 0.002, "output_hz": 50, "stop_at_rest": True},
    road__node_spacing_m=1.0, road__length_m=100, initial__heading_deg=12,
    guardrails=[{"type": "concrete_parapet", "nodes_m": [[0, 5.0, 0], [100, 5.0, 0]]}],
    driver={"brake": [{"t_s": 1.6, "pedal_force_N": 0}, {"t_s": 1.8, "pedal_force_N": 500}]},
    brakes={"abs": True, "braked_wheels": "all"},
    evidence=[{"kind": "impact", "label": "scrape on the parapet", "guardrail": 0, "x_m": 31.6, "y_m": 5.0,
               "tolerance_m": 0.5},
              {"kind": "rest", "label": "rest position (survey)", "x_m": 55.3, "y_m": 3.15, "heading_deg": -7.0,
               "tolerance_m": 0.5, "tolerance_deg": 5}],
    unknowns=[unknown("/initial/speed_kmh", 40, 100), unknown("/initial/heading_deg", 5, 20)]))
write("reconstruction/brake_time_undetermined.json", case(
    "Reconstruction: speed and brake time from a rest position only",
    "Only the rest position is known, but both the initial speed and the moment braking began are unknown: a "
    "later full brake at a lower speed ends at the same place, so the evidence cannot fix when the pedal reached full "
    "force and `reconstruct` reports it as not determined. Evidence from a run at 72 km/h, full force at 0.5 s.",
    **RECON,
    evidence=[{"kind": "rest", "label": "rest position (survey)", "x_m": 37.9, "y_m": -1.70, "tolerance_m": 0.3}],
    unknowns=[unknown("/initial/speed_kmh", 50, 90), unknown("/driver/brake/1/t_s", 0.35, 1.5)]))


# ---- collisions between vehicles (issue 18; docs/collision.md) ----
def vehicle(name, preset, x, y, heading_deg, speed_kmh, brake, abs_on=True):
    return {"name": name, "vehicle": {"preset": preset},
            "initial": {"x_m": x, "y_m": y, "heading_deg": heading_deg, "speed_kmh": speed_kmh},
            "driver": {"brake": brake}, "brakes": {"abs": abs_on, "braked_wheels": "all"}}


def brake_at(t_s, force_N=600):
    return [{"t_s": t_s, "pedal_force_N": 0}, {"t_s": t_s + 0.2, "pedal_force_N": force_N}]


def collision_case(name, description, vehicles, model, duration_s, dt_s, **changes):
    c = case(name, description, vehicle=None, initial=None, driver=None, brakes=None,
             simulation={"duration_s": duration_s, "dt_s": dt_s, "output_hz": 100, "stop_at_rest": True}, **changes)
    c["vehicles"] = vehicles
    c["collision"] = {"model": model, "restitution": 0.1, "contact_friction": 0.5}
    return c


# Right-angle junction: the sedan crosses eastbound at 50 km/h; the compact car, northbound on the side street at
# 40 km/h, brakes too late and strikes the sedan's right side just ahead of its CG about 1.5 s in. The crossing is an
# explicit mesh (the road generator makes one carriageway): written here beside the case, imported through assimp.
# At 0.5 ms steps: check-step converges there (at 1 ms the sedan's final position moved 0.8 %, session 14).
JUNCTION_MAIN_Y = (-3.5, 3.5)    # the main road's edges (m), along x
JUNCTION_SIDE_X = (26.0, 33.0)   # the side street's edges (m), along y; the compact drives its right lane


def write_crossing_mesh(rel, x_range, y_range, step):
    """A flat plan grid of squares (two triangles each), the squares inside either road 'carriageway', the rest
    'verge' (materials in the .mtl beside it)."""
    base = os.path.join(ROOT, "cases", rel)
    nx, ny = int((x_range[1] - x_range[0]) / step), int((y_range[1] - y_range[0]) / step)
    lines = ["# Crossroads for cases/collision/junction_right_angle.json, written by tools/make_cases.py. z up, m.",
             f"mtllib {os.path.basename(base)}.mtl", "o crossing"]
    for j in range(ny + 1):
        for i in range(nx + 1):
            lines.append(f"v {x_range[0] + i * step:g} {y_range[0] + j * step:g} 0")
    faces = {"carriageway": [], "verge": []}
    for j in range(ny):
        for i in range(nx):
            cx, cy = x_range[0] + (i + 0.5) * step, y_range[0] + (j + 0.5) * step
            on_road = JUNCTION_MAIN_Y[0] < cy < JUNCTION_MAIN_Y[1] or JUNCTION_SIDE_X[0] < cx < JUNCTION_SIDE_X[1]
            a = j * (nx + 1) + i + 1  # OBJ indices start at 1
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            faces["carriageway" if on_road else "verge"] += [f"f {a} {b} {c}", f"f {a} {c} {d}"]
    for mat, fs in faces.items():
        lines += [f"usemtl {mat}"] + fs
    with open(base + ".obj", "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(base + ".mtl", "w") as f:
        f.write("newmtl carriageway\nKd 0.25 0.25 0.25\n\nnewmtl verge\nKd 0.35 0.5 0.25\n")


write_crossing_mesh("collision/junction_crossing", (0.0, 80.0), (-30.0, 14.0), 1.0)
junction = [vehicle("sedan", "mid_sedan", 10.0, -1.75, 0, 50, brake_at(2.2)),
            vehicle("compact", "compact_car", 31.1, -21.1, 90, 40, brake_at(1.3))]
write("collision/junction_right_angle.json", collision_case(
    "Right-angle junction collision, 50 and 40 km/h",
    "A sedan crosses eastbound at 50 km/h; a compact car from the side street (northbound, 40 km/h) brakes too late "
    "and strikes the sedan's right side at about 1.5 s. Impulse model. The crossroads (7 m carriageways, grass "
    "verges) is the mesh junction_crossing.obj beside the case.",
    junction, "impulse", 5.0, 0.0005,
    road={"generator": "import", "surface": "dry_asphalt",
          "import": {"file": "junction_crossing.obj", "materials": {"carriageway": "dry_asphalt", "verge": "grass"}}}))

# Rear-end: the compact car ahead brakes hard (ABS) from 50 km/h; the sedan 20 m behind at 60 km/h brakes only at
# 2.2 s and runs into it as it comes to rest. Soft contact: the crush profiles of the sedan's front and the
# compact car's rear.
rear_end = [vehicle("lead", "compact_car", 30.2, -1.75, 0, 50, brake_at(0.5, 700)),
            vehicle("follower", "mid_sedan", 6.0, -1.75, 0, 60, brake_at(2.2, 700))]
write("collision/rear_end_braking.json", collision_case(
    "Rear-end collision into a braking car",
    "A compact car brakes hard (ABS) from 50 km/h; the sedan 20 m behind at 60 km/h brakes only at 2.2 s and runs "
    "into it as it comes to rest. Soft contact: crush stiffness per vehicle zone with hysteresis (docs/collision.md).",
    rear_end, "soft", 6.0, 0.0005, road__length_m=120))

# Offset head-on: an SUV drifting over the centre line meets a sedan with about half its width; the heavier SUV
# throws the sedan back at walking pace, yawing, and its rear swings into the parapet on its side. Both brake 0.8 s
# after the impact.
head_on = [vehicle("sedan", "mid_sedan", 5.0, -1.75, 0, 70, brake_at(2.2)),
           vehicle("suv", "suv", 65.0, -0.9, 180, 60, brake_at(2.2))]
parapets = [{"type": "concrete_parapet", "nodes_m": [[0, y, 0], [120, y, 0]]} for y in (-5.0, 5.0)]
write("collision/offset_head_on_guardrail.json", collision_case(
    "Offset head-on collision followed by a guardrail impact",
    "A sedan at 70 km/h meets an SUV at 60 km/h that has drifted over the centre line, left fronts overlapping by "
    "about 1 m at 1.5 s; the sedan is thrown back, yawing, and its rear swings into the parapet. Impulse model.",
    head_on, "impulse", 6.0, 0.001, road__length_m=120, guardrails=parapets))

# ---- Reconstruction of a collision (docs/reconstruction.md): the junction above, both speeds unknown ----
# Made cheap to search: a 1 m mesh, lumped brake lines, 2 ms steps (check-step converges there since session 15's
# path trapezoid and implicit lumped lines: 0.07 / 0.13 %; it scattered at 1 ms, and in session 14 the sedan's stop
# moved 1.1 % from 2 ms); both drivers brake from about the impact.
# Evidence from a run at 50 and 40 km/h (session 15's model, lumped lines implicit at 1 ms sub-steps, at the case's
# 2 ms: rest of the sedan at (38.37, -1.66) heading -22.8 degrees, of the compact at (32.80, -2.20) heading 40.5
# degrees, impact point (31.10, -2.64) at 1.53 s, the compact's speed 1 s before it 39.7 km/h), rounded
# and moved within the tolerances by the offsets first used (sedan +0.37 / -0.2 m, +3 deg; compact -0.34 / +0.41 m,
# +2.6 deg; impact +0.2 / -0.06 m; speed +0.8 km/h). Session 14's model (1 ms) had the sedan at (38.46, -1.65),
# -22.1 deg and the compact at (32.84, -2.18), 39.8 deg; session 13's the sedan at (38.99, -2.14), -29.7 deg
# and the compact at (32.80, -2.20), 40.8 deg; until session 13 it was an earlier model's run (sedan at
# (40.53, -1.50), -23.0 deg; compact at (33.34, -1.81), 21.4 deg): each model's own run, as later models no longer
# reproduce an earlier one's within the tolerances.
recon_junction = [vehicle("sedan", "mid_sedan", 10.0, -1.75, 0, 45, brake_at(1.3)),
                  vehicle("compact", "compact_car", 31.1, -21.1, 90, 45, brake_at(1.3))]
for v in recon_junction:
    v["brakes"]["lines"] = "lumped"
c = collision_case(
    "Reconstruction: right-angle junction collision, both speeds unknown",
    "The junction collision of collision/junction_right_angle.json with both drivers braking from about the "
    "impact. The scene gives both rest positions and headings and the point of impact; the compact car's EDR its "
    "speed 1 s before the impact. Unknowns: both initial speeds. Evidence from a run at 50 and 40 km/h.",
    recon_junction, "impulse", 5.5, 0.002, road__length_m=60, road__node_spacing_m=1.0,
    road__off_road={"surface": "dry_asphalt"})
c["simulation"]["output_hz"] = 50
c["evidence"] = [
    {"kind": "rest", "vehicle": "sedan", "label": "sedan at rest (survey)", "x_m": 38.7, "y_m": -1.9,
     "heading_deg": -20, "tolerance_m": 1.0, "tolerance_deg": 10},
    {"kind": "rest", "vehicle": "compact", "label": "compact at rest (survey)", "x_m": 32.5, "y_m": -1.8,
     "heading_deg": 43, "tolerance_m": 1.0, "tolerance_deg": 10},
    {"kind": "impact", "vehicle": "sedan", "other_vehicle": "compact", "label": "debris field centre",
     "x_m": 31.3, "y_m": -2.7, "tolerance_m": 0.5},
    {"kind": "speed", "vehicle": "compact", "label": "compact EDR pre-crash speed", "event": "impact", "t_s": -1.0,
     "speed_kmh": 40.5, "tolerance_kmh": 2.0}]
c["unknowns"] = [unknown("/vehicles/0/initial/speed_kmh", 40, 60), unknown("/vehicles/1/initial/speed_kmh", 30, 50)]
write("reconstruction/junction_two_speeds.json", c)
