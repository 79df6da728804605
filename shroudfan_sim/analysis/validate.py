"""Model versus the independent reference models over the paper's ranges; writes a markdown
and a JSON table (with error figures) and plots (`shroudfan-sim validate --out DIR`)."""

from __future__ import annotations

import json
import math
import os

import numpy as np

from ..io.jsonable import jsonable
from . import reference as ref
from ..model import trim
from ..model.ground import tau_of
from ..model.atmosphere import RHO0
from ..model.hull import hull_loads
from ..model.params import PI
from ..model.slots import OUT
from ..model.vehicle import Vehicle

OI = OUT.I

HR_RING = (0.5, 1.0, 2.0, 3.0)
PITCH_DEG = np.arange(-30.0, 31.0, 5.0)
W_I = 15.0


def hull_increments(vehicle, h_over_r, pitch, w_i=W_I):
    """(dCX, dCZ, dCm) of the hull model in hover at this pitch and height (paper, Fig. 7b-d)."""
    P = vehicle.P
    lam = (-math.sin(pitch), 0.0, math.cos(pitch))
    g = hull_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, w_i, *lam, tau_of(h_over_r), 0.0, RHO0, P)
    o = hull_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, w_i, *lam, 0.0, 0.0, RHO0, P)
    return g.CX - o.CX, g.CZ - o.CZ, g.Cm - o.Cm


def _err(model, reference):
    d = np.asarray(model) - np.asarray(reference)
    return {"rms": float(np.sqrt(np.mean(d**2))), "max": float(np.max(np.abs(d)))}


def run(out_dir, vehicle=None, plots=True):
    os.makedirs(out_dir, exist_ok=True)
    veh = vehicle or Vehicle()
    free = Vehicle(veh.params, shrouded=False)
    R = veh.params.R
    res = {}
    # 1. rotor in ground effect (Fig. 9a): free rotor at equal power vs Cheeseman-Bennett, Hayden
    hr = np.linspace(0.5, 3.0, 11)
    model = np.array([trim.thrust_ratio_equal_power(free, h) for h in hr])
    cb = ref.cheeseman_bennett(hr)
    hay = ref.hayden(hr)
    res["rotor_ground_effect"] = {
        "h_over_r": hr.tolist(),
        "model_free_rotor": model.tolist(),
        "cheeseman_bennett": cb.tolist(),
        "hayden": hay.tolist(),
        "error_vs_cheeseman_bennett": _err(model, cb),
        "error_vs_hayden": _err(model, hay),
    }
    # 2. static thrust of the shroud (Fig. 8) vs ideal ducted-fan momentum theory, equal power
    gains = []
    for c in (0.12, 0.16, 0.2, 0.24, 0.28):
        gains.append(trim.vertical_force(veh, c)[0] / trim.vertical_force(free, c)[0])
    ideal = float(ref.ducted_fan_thrust_ratio(1.0))
    res["shroud_static_thrust"] = {
        "collectives": [0.12, 0.16, 0.2, 0.24, 0.28],
        "model_ratio": gains,
        "ideal_ducted_fan_sigma_1": ideal,
        "error": _err(gains, [ideal] * len(gains)),
    }
    # 3. hover momentum theory of the rotors
    lam = []
    ct = []
    for c in (0.12, 0.2, 0.28):
        o = trim.vertical_force(free, c)[1]
        lam.append(o[OI.rot_lambda_i])
        ct.append(o[OI.rot_CT])
    res["hover_momentum"] = {
        "lambda_i": lam,
        "sqrt_CT_over_2": [math.sqrt(x / 2) for x in ct],
        "error": _err(lam, [math.sqrt(x / 2) for x in ct]),
    }
    # 4. hull lift loss in hover (Fig. 7a) vs the single-jet suckdown correlation
    hl = np.linspace(1.0, 4.0, 13)
    z0 = veh.params.values["hull.Z0"]
    model_ll = np.array([hull_increments(veh, h, 0.0)[1] / z0 for h in hl])
    v = veh.params.values
    D, d = v["geometry.overall_diameter"], v["geometry.rotor_diameter"]
    corr = ref.jet_suckdown(hl * R / d, math.pi * (D * D - d * d) / 4, math.pi * d * d / 4) / (
        0.25 / 1.25
    )
    res["hull_lift_loss"] = {
        "h_over_r": hl.tolist(),
        "h_over_D_minus_d": (hl * R / (D - d)).tolist(),
        "model_dL_over_L": model_ll.tolist(),
        "suckdown_correlation": corr.tolist(),
        "error": _err(model_ll, corr),
    }
    # 5. hull increments vs the rigid vortex ring near a wall (Fig. 7b-d)
    ring = {}
    a_ring = 0.25 * (D + d)  # the circle through the centres of the hull cross-sections
    for h in HR_RING:
        # pitches at which the tilted ring stays clear of the wall by at least 0.1 R
        ok = np.array(
            [h * R - a_ring * math.sin(math.radians(abs(t))) > 0.1 * R for t in PITCH_DEG]
        )
        m = np.array([hull_increments(veh, h, math.radians(t)) for t in PITCH_DEG])
        r = np.array(
            [
                ref.vortex_ring_ground_increments(
                    h, math.radians(t), R=R, ring_radius=a_ring, w_i=W_I, D=D
                )
                if o
                else (math.nan,) * 3
                for t, o in zip(PITCH_DEG, ok)
            ]
        )
        ring[f"{h:g}"] = {
            "model": m.tolist(),
            "vortex_ring": r.tolist(),
            "pitch_range_deg": [float(PITCH_DEG[ok].min()), float(PITCH_DEG[ok].max())],
            "error": {k: _err(m[ok, i], r[ok, i]) for i, k in enumerate(("dCX", "dCZ", "dCm"))},
            "slope_dCm_dtheta": {
                "model": float(np.polyfit(np.radians(PITCH_DEG[4:9]), m[4:9, 2], 1)[0]),
                "vortex_ring": float(np.polyfit(np.radians(PITCH_DEG[4:9]), r[4:9, 2], 1)[0]),
            },
        }
    res["hull_vs_vortex_ring"] = {"pitch_deg": PITCH_DEG.tolist(), "by_h_over_r": ring}
    # 6. dynamic ground effect of the rotors (Fig. 10e): thrust increment vs sink rate, the
    #    model's point-source image against the distributed actuator disk and its image
    res["rotor_dynamic_ground_effect"] = dynamic_ground_effect(veh)
    # 7. the model's sink-rate derivative of the hull C_z at alpha = 90 deg vs k (Fig. 7e);
    #    no independent reference is built for it
    res["hull_dCz_dgamma"] = dcz_dgamma(veh)
    with open(os.path.join(out_dir, "validation.json"), "w") as f:
        json.dump(jsonable(res), f, indent=1)
    with open(os.path.join(out_dir, "validation.md"), "w") as f:
        f.write(markdown(res))
    if plots:
        _plots(res, out_dir)
    return res


def dynamic_ground_effect(veh):
    R = veh.params.R
    c0 = trim.hover(veh).collective
    out = {}
    for h in (0.5, 1.0, 2.0):
        rows = []
        for vs in (0.5, 1.0, 2.0, 3.0):
            x, E = veh.condition(h_over_r=h, sink_rate=vs)
            o, _ = veh.evaluate(x, [0, 0, c0, 0], E)
            scale = o[OI.density] * math.pi * R * R * (veh.params.omega * R) ** 2
            dT = o[OI.rot_dCT_dynamic] * scale
            w_d = o[OI.w_D]
            T = o[OI.rot_thrust]
            rows.append(
                {
                    "sink_rate": vs,
                    "sink_over_w_D": vs / w_d,
                    "model_dT_over_T": dT / T,
                    "actuator_disk_dT_over_T": ref.dynamic_ground_effect_thrust(h, vs, w_d, R=R)
                    / T,
                }
            )
        m = [q["model_dT_over_T"] for q in rows]
        a = [q["actuator_disk_dT_over_T"] for q in rows]
        out[f"{h:g}"] = {
            "rows": rows,
            "error": _err(m, a),
            "ratio_model_to_disk": float(np.mean(np.array(m) / np.array(a))),
        }
    return out


def dcz_dgamma(veh):
    ks = np.linspace(0.1, 3.0, 30)
    S = veh.P[PI.S]
    out = {"k": ks.tolist()}
    for h in (0.5, 1.0, 2.0):
        vals = []
        for k in ks:
            w = k * W_I / (1 + k)
            d = 1e-3
            up = hull_loads(0, 0, w, 0, 0, 0, W_I, 0, 0, 1, tau_of(h), d * w, RHO0, veh.P)
            dn = hull_loads(0, 0, w, 0, 0, 0, W_I, 0, 0, 1, tau_of(h), -d * w, RHO0, veh.P)
            vals.append((up.Z - dn.Z) / (0.5 * RHO0 * up.Vf**2 * S) / (2 * d))
        out[f"{h:g}"] = vals
    return out


def markdown(res):
    L = [
        "# shroudfan_sim: model versus reference models",
        "",
        "| comparison | range | RMS error | max error |",
        "|---|---|---|---|",
    ]
    e = res["rotor_ground_effect"]
    L.append(
        f"| free-rotor T/T_inf (equal power) vs Cheeseman-Bennett | h/R 0.5-3 | "
        f"{e['error_vs_cheeseman_bennett']['rms']:.2e} | "
        f"{e['error_vs_cheeseman_bennett']['max']:.2e} |"
    )
    L.append(
        f"| free-rotor T/T_inf vs Hayden | h/R 0.5-3 | {e['error_vs_hayden']['rms']:.2e} | "
        f"{e['error_vs_hayden']['max']:.2e} |"
    )
    e = res["shroud_static_thrust"]
    L.append(
        f"| shrouded / free static thrust vs ideal ducted fan (2 sigma)^(1/3), sigma = 1 | "
        "collective "
        f"0.12-0.28 rad | {e['error']['rms']:.2e} | {e['error']['max']:.2e} |"
    )
    e = res["hover_momentum"]
    L.append(
        f"| hover lambda_i vs momentum theory sqrt(C_T/2) | collective 0.12-0.28 rad | "
        f"{e['error']['rms']:.1e} | "
        f"{e['error']['max']:.1e} |"
    )
    e = res["hull_lift_loss"]
    L.append(
        f"| hull Delta L/L_inf vs single-jet suckdown correlation | h/R 1-4 | "
        f"{e['error']['rms']:.3f} | "
        f"{e['error']['max']:.3f} |"
    )
    for h, d in res["hull_vs_vortex_ring"]["by_h_over_r"].items():
        for k, v in d["error"].items():
            lo, hi = d["pitch_range_deg"]
            L.append(
                f"| hull {k} vs vortex ring near a wall | h/R {h}, pitch {lo:g}..{hi:g} deg | "
                f"{v['rms']:.3f} | "
                f"{v['max']:.3f} |"
            )
    for h, d in res["rotor_dynamic_ground_effect"].items():
        L.append(
            f"| rotor Delta T/T of a sink rate 0.5-3 m/s vs distributed actuator disk + image | "
            f"h/R {h} | "
            f"{d['error']['rms']:.2e} | {d['error']['max']:.2e} "
            f"(model/disk {d['ratio_model_to_disk']:.2f}) |"
        )
    L += [
        "",
        "Pitch-moment slope dCm/dtheta (1/rad) near theta = 0:",
        "",
        "| h/R | model | vortex ring |",
        "|---|---|---|",
    ]
    for h, d in res["hull_vs_vortex_ring"]["by_h_over_r"].items():
        s = d["slope_dCm_dtheta"]
        L.append(f"| {h} | {s['model']:+.3f} | {s['vortex_ring']:+.3f} |")
    return "\n".join(L) + "\n"


def _plots(res, out_dir):
    from .plots import pyplot

    plt = pyplot()
    e = res["rotor_ground_effect"]
    _line_plot(
        plt,
        os.path.join(out_dir, "rotor_ground_effect.png"),
        e["h_over_r"],
        [
            (e["model_free_rotor"], "-", "model, free rotor"),
            (e["cheeseman_bennett"], "-.", "Cheeseman-Bennett"),
            (e["hayden"], "--", "Hayden"),
        ],
        "h/R",
        "T / T_inf at equal power",
    )
    ring = res["hull_vs_vortex_ring"]
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.2))
    for i, (name, a) in enumerate(zip(("Delta C_x", "Delta C_z", "Delta C_m"), axs)):
        for j, (h, d) in enumerate(ring["by_h_over_r"].items()):
            m = np.array(d["model"])
            r = np.array(d["vortex_ring"])
            a.plot(ring["pitch_deg"], m[:, i], "-", color=f"C{j}", label=f"model h/R = {h}")
            a.plot(
                ring["pitch_deg"],
                r[:, i],
                "o",
                ms=3,
                color=f"C{j}",
                label=f"vortex ring h/R = {h}",
            )
        a.set_title(name + " in hover vs pitch")
        a.set_xlabel("pitch, deg")
        a.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "hull_vs_vortex_ring.png"), dpi=110)
    plt.close(fig)
    e = res["hull_lift_loss"]
    _line_plot(
        plt,
        os.path.join(out_dir, "hull_lift_loss.png"),
        e["h_over_D_minus_d"],
        [
            (e["model_dL_over_L"], "-", "model"),
            (e["suckdown_correlation"], "o", "single-jet suckdown correlation"),
        ],
        "h / (D - d)",
        "Delta L / L_inf of the hull (hover)",
    )


def _line_plot(plt, path, x, series, xlabel, ylabel):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for y, style, label in series:
        ax.plot(x, y, style, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
