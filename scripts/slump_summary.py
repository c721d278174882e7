#!/usr/bin/env python3
"""Table of the slump runs (concal simulate-slump --json results) in a folder, with the theory
beside each: the Hu–de Larrard / Roussel 2006 band and the Roussel–Coussot pancake spread.
Usage: python3 scripts/slump_summary.py DIR"""
import json
import pathlib
import sys

rows = []
for path in sorted(pathlib.Path(sys.argv[1]).glob("*.json")):
    try:
        r = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        print(f"{path}: unreadable ({e})")
        continue
    if "slump_mm" not in r:
        continue
    p, th = r["params"], r["theory"]
    band = sorted([th["hu_de_larrard_slump_mm"], th["roussel_2006_slump_mm"]])
    steps = max(1, r["steps"])
    state = "rest" if r["stopped"] else ("FAIL" if r["failed"] else
                                         ("wall" if r["stop_reason"].startswith("wall") else "end"))
    rows.append((path.stem, p.get("tau_y_Pa", 0.0), p.get("mu_p_Pas", p.get("mu_Pas", 0.0)),
                 r["density_kgm3"], 1e3 * r["dp_m"], r["slump_mm"], r["spread_mm"],
                 r["spread_area_mm"], f"{band[0]:.0f}-{band[1]:.0f}",
                 th["roussel_coussot_spread_mm"], state, r["final_time_s"],
                 r["last_second_slump_change_mm"], r["particles"], r["steps"], r["wall_s"],
                 r["picard_iterations"] / steps, r["cg_iterations"] / steps,
                 r["paste_particles_lost"], "LEAK" if r["leaked_through_plate"] else "ok"))
head = ("case", "tau_y_Pa", "mu_p_Pas", "rho", "dp_mm", "slump_mm", "spread_mm", "area_d_mm",
        "band_mm", "RC_spread_mm", "end", "t_s", "last_s_mm", "particles", "steps", "wall_s",
        "picard", "cg", "lost", "plate")
fmt = ("{:<16} {:>8.0f} {:>8.4g} {:>5.0f} {:>5.1f} {:>8.1f} {:>9.1f} {:>9.1f} {:>9} {:>12.0f} "
       "{:>4} {:>5.2f} {:>9.2f} {:>9} {:>6} {:>7.1f} {:>6.2f} {:>5.1f} {:>4} {:>5}")
print(" ".join(f"{h:>{w}}" if i else f"{h:<16}" for i, (h, w) in
               enumerate(zip(head, (16, 8, 8, 5, 5, 8, 9, 9, 9, 12, 4, 5, 9, 9, 6, 7, 6, 5, 4, 5)))))
for row in rows:
    print(fmt.format(*row))
