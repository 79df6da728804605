"""Ship and wind models: motion statistics per sea state, long-record spectrum checks and the
per-step cost (python bench/bench_ship_wind.py).  Not a test: prints figures."""

import math
import os
import sys
import time

import numpy as np
from scipy.signal import welch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from shroudfan_sim.world import ship as S  # noqa: E402
from shroudfan_sim.world import wind as W  # noqa: E402


def stats_table(speed_kn=10.0, rel_deg=45.0, seed=1, hours=3.0):
    print(
        f"\nDefault frigate at {speed_kn:g} kn, waves from {rel_deg:g} deg off the bow "
        f"(short-crested cos^2), seed {seed}"
    )
    print(
        "significant single amplitude 2 sigma / RMS sigma / mean zero-crossing period T_z "
        "(encounter)"
    )
    print(
        "SS  Hs[m] Tp[s] | heave m (2s/rms/Tz) | roll deg (2s/rms/Tz) | pitch deg (2s/rms/Tz) "
        "| spot vertical m (2s/rms/Tz), vel rms m/s | record: heave rms, roll rms, pitch rms"
    )
    t = np.arange(0.0, hours * 3600.0, 0.2)
    for ss in (3, 4, 5, 6):
        sh = S.Ship(
            sea_state=ss,
            speed=speed_kn * S.KNOT,
            wave_from_relative=math.radians(rel_deg),
            seed=seed,
        )
        st = sh.statistics()
        rec = sh.motions(t)[0]
        h, r, p, z = st["heave"], st["roll"], st["pitch"], st["spot_vertical"]
        d = math.degrees
        print(
            f"{ss}  {sh.sea.hs:5.2f} {sh.sea.tp:5.1f} | {h['significant_amplitude']:.2f}"
            f"/{h['rms']:.2f}/{h['zero_crossing_period']:.1f}"
            f" | {d(r['significant_amplitude']):.2f}/{d(r['rms']):.2f}"
            f"/{r['zero_crossing_period']:.1f}"
            f" | {d(p['significant_amplitude']):.2f}/{d(p['rms']):.2f}"
            f"/{p['zero_crossing_period']:.1f}"
            f" | {z['significant_amplitude']:.2f}/{z['rms']:.2f}/{z['zero_crossing_period']:.1f}"
            f", {z['velocity_rms']:.2f}"
            f" | {rec[:, 2].std():.3f}, {d(rec[:, 3].std()):.3f}, {d(rec[:, 4].std()):.3f}"
        )
    print(
        "ensemble over seeds 0-9 (mean +- sd of the realisations' RMS): heave m, roll deg, "
        "pitch deg, spot vertical m"
    )
    for ss in (3, 4, 5, 6):
        rows = np.array(
            [
                [
                    v["heave"]["rms"],
                    math.degrees(v["roll"]["rms"]),
                    math.degrees(v["pitch"]["rms"]),
                    v["spot_vertical"]["rms"],
                ]
                for v in (
                    S.Ship(
                        sea_state=ss,
                        speed=speed_kn * S.KNOT,
                        wave_from_relative=math.radians(rel_deg),
                        seed=k,
                    ).statistics()
                    for k in range(10)
                )
            ]
        )
        print(
            f"SS{ss}: "
            + ", ".join(f"{m:.3f} +- {s_:.3f}" for m, s_ in zip(rows.mean(0), rows.std(0)))
        )


def spectrum_checks():
    print(
        "\nWave elevation at a fixed point, 6 h record, dt 0.5 s: 4 sigma vs H_s, "
        "and Welch/Bretschneider band ratios"
    )
    for ss in (3, 4, 5, 6):
        hs, tp = S.sea_state(ss)
        sea = S.make_seaway(hs, tp, 0.0, seed=ss)
        t = np.arange(0, 6 * 3600, 0.5)
        z = sea.elevation(t)
        f, p = welch(z, fs=2.0, nperseg=2048)
        w, pw = 2 * math.pi * f, p / (2 * math.pi)
        wp = 2 * math.pi / tp
        th = S.bretschneider(w, hs, tp)
        edges = wp * np.array([0.7, 0.85, 1.0, 1.2, 1.5, 2.0, 3.0])
        r = [
            np.trapezoid(pw[(w >= a) & (w < b)], w[(w >= a) & (w < b)])
            / np.trapezoid(th[(w >= a) & (w < b)], w[(w >= a) & (w < b)])
            for a, b in zip(edges[:-1], edges[1:])
        ]
        print(
            f"SS{ss}: Hs {hs:.2f} m, record 4 sigma {4 * z.std():.3f} m "
            f"({(4 * z.std() / hs - 1) * 100:+.2f} %), band ratios "
            + " ".join(f"{x:.3f}" for x in r)
        )
    print("\nHeave, long-crested head seas, 10 kn, SS5, 4.5 h: record variance vs int |X3|^2 S dw")
    U = 10 * S.KNOT
    sh = S.Ship(
        sea_state=5,
        speed=U,
        wave_from_relative=0.0,
        spreading_exponent=0.0,
        seed=5,
        components=400,
    )
    hv = sh.motions(np.arange(2**16) * 0.25)[0][:, 2]
    w = np.linspace(0.05, 6, 200001)
    var = np.trapezoid(
        np.abs(sh.rao(w, math.pi)[2]) ** 2 * S.bretschneider(w, sh.sea.hs, sh.sea.tp), w
    )
    print(
        f"  heave rms record {hv.std():.4f} m, theory {math.sqrt(var):.4f} m "
        f"({(hv.std() / math.sqrt(var) - 1) * 100:+.2f} %)"
    )
    print(
        "\nDryden / von Karman turbulence, V = 30 m/s, h = 10 m, W20 = 12 m/s, "
        "2^17 samples at 50 Hz"
    )
    for model, psd in (("dryden", W.dryden_psd), ("von_karman", W.von_karman_psd)):
        sigma, L = W.low_altitude(10.0, 12.0)
        x = W.Turbulence(model, seed=3).series(2**17, 0.02, 30.0, 10.0, 12.0)
        f, p = welch(x, fs=50.0, nperseg=4096, axis=0)
        wq = 2 * math.pi * f
        line = []
        for i, c in enumerate("uvw"):
            wc = 30.0 / L[i]
            rs = []
            for a, b in ((0.3 * wc, wc), (wc, 3 * wc), (3 * wc, 10 * wc), (10 * wc, 30 * wc)):
                if b > 0.25 * 2 * math.pi * 50:
                    continue
                m = (wq >= a) & (wq < b)
                rs.append(
                    np.trapezoid(p[m, i] / (2 * math.pi), wq[m])
                    / np.trapezoid(psd(wq[m], sigma[i], L[i], 30.0, c), wq[m])
                )
            line.append(
                f"{c}: sigma {x[:, i].std():.3f}/{sigma[i]:.3f} bands "
                + " ".join(f"{r:.3f}" for r in rs)
            )
        print(f"  {model}: " + "; ".join(line))


def timing():
    sh = S.Ship(sea_state=4)
    n = 4000
    t0 = time.perf_counter()
    for i in range(n):
        sh.ground_plane(i * 0.0025)
    t_ship = (time.perf_counter() - t0) / n
    out = {}
    for label, kw in (("mean+Dryden", dict(airwake=None)), ("mean+Dryden+hangar wake", {})):
        w = W.wind_for_wod(sh, 15.0, math.radians(30), seed=1, **kw)
        p = sh.spot(0.0).position + [0, 0, -3]
        t0 = time.perf_counter()
        for i in range(1, n + 1):
            w.velocity(i * 0.0025, p, (5.0, 0.0, 0.0))
        out[label] = (time.perf_counter() - t0) / n
    print(
        f"\nper step: Ship.ground_plane {t_ship * 1e6:.0f} us; "
        + "; ".join(f"Wind.velocity ({k}) {v * 1e6:.0f} us" for k, v in out.items())
        + "  (400 Hz step budget 2500 us)"
    )


if __name__ == "__main__":
    stats_table()
    spectrum_checks()
    timing()
