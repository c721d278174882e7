#!/usr/bin/env python3
"""Generate the sample raw vane-rheometer logs in data/logs/ from stated material parameters.

The seed paper's measured tables are not available (docs/references.md, "The seed paper"), so the
sample logs are synthetic: a stated true rheology, the seed's geometry and ICAR-like protocols,
turned into torque through the six-region closed form (seed Eq. 39, corrected). This file is an
independent implementation of that closed form (pure Python, no concal code), so fitting these
logs with concal also checks concal's forward model against a second implementation.

What a real log has and these logs imitate:
  * a breakdown (pre-shear) period: torque starts high and decays (thixotropic structure);
  * speed steps with a short ramp, torque overshoot/undershoot decaying after each change;
  * sensor noise (AR(1), correlation time 0.1 s) proportional to the torque plus a floor;
  * aggregate hits: short one-sided spikes of 10-40 % of the torque, Poisson in time;
  * encoder noise on the speed.
Deterministic: each log has its own fixed seed. Run `python3 data/generate_logs.py` to rewrite
data/logs/*.csv and data/logs/truth.json (the true parameters the tests compare against).
"""
import json
import math
import os
import random

# Seed geometry: D = h = 0.127 m, z1 = z2 = 0.114 m, Dt = 0.38 m.
D, H, Z, DT = 0.127, 0.127, 0.114, 0.38
E = (DT - D) / 2.0


def torque_hb(tau_y, k, n, speed_rps):
    """Six-region torque (seed Eq. 39 corrected): T = A*tau_y + C(n)*k*(2 pi N)^n."""
    a = math.pi * D * D * (Z + H / 2.0 + D / 6.0)
    c = (math.pi * D * D / 2.0) * ((H + 2.0 * Z / (n + 1.0)) * (D / (2.0 * E)) ** n
                                    + 2.0 * (D / 2.0) ** (n + 1.0) / ((n + 3.0) * Z ** n))
    return a * tau_y + c * k * (2.0 * math.pi * speed_rps) ** n


MIXES = {
    # name: true law, protocol and file format
    "E1": dict(model="bingham", tau_y_Pa=400.0, K=40.0, n=1.0,
               breakdown=(0.60, 20.0), steps=[0.55, 0.475, 0.40, 0.325, 0.25, 0.175], step_s=7.0,
               rate_hz=50.0, seed=11, fmt="csv_si",
               note="conventional concrete, Bingham; paper protocol (0.55 -> 0.175 rev/s, "
                    "step 0.075) after a separate 20 s breakdown at 0.60 rev/s"),
    "E2": dict(model="herschel-bulkley", tau_y_Pa=250.0, K=60.0, n=0.75,
               breakdown=(0.55, 20.0), steps=[0.55, 0.475, 0.40, 0.325, 0.25, 0.175], step_s=7.0,
               rate_hz=50.0, seed=22, fmt="csv_paren",
               note="shear-thinning mix; breakdown contiguous with the first step (ICAR style)"),
    "E3": dict(model="herschel-bulkley", tau_y_Pa=120.0, K=25.0, n=1.35,
               breakdown=(0.60, 20.0), steps=[0.60, 0.50, 0.40, 0.30, 0.20, 0.15, 0.10, 0.05],
               step_s=8.0, rate_hz=25.0, seed=33, fmt="semicolon_rpm",
               note="shear-thickening self-compacting mix; 8 steps; European export (';', "
                    "decimal comma, rpm)"),
    "E4": dict(model="bingham", tau_y_Pa=1500.0, K=80.0, n=1.0,
               breakdown=(0.60, 25.0), steps=[0.55, 0.475, 0.40, 0.325, 0.25, 0.175], step_s=7.0,
               rate_hz=100.0, seed=44, fmt="tab_ms_mNm",
               note="stiff low-slump mix, frequent aggregate hits; tab-separated, ms and mN·m"),
    "bench_10k": dict(model="herschel-bulkley", tau_y_Pa=300.0, K=45.0, n=0.9,
                      breakdown=(0.60, 20.0),
                      steps=[0.60, 0.55, 0.50, 0.45, 0.40, 0.35, 0.30, 0.25, 0.20, 0.15],
                      step_s=18.0, rate_hz=50.0, seed=55, fmt="csv_si",
                      note="10 000-sample log for bench/fit_bench (10 steps of 18 s at 50 Hz)"),
}


def synthesize(mix):
    rng = random.Random(mix["seed"])
    dt = 1.0 / mix["rate_hz"]
    ramp_s = 0.3
    # The speed programme: (speed, duration) segments, breakdown first.
    segments = [mix["breakdown"]] + [(s, mix["step_s"]) for s in mix["steps"]]
    if mix["name"] == "bench_10k":
        total = sum(d for _, d in segments)
        scale = (10000 * dt) / total
        segments = [(s, d * scale) for s, d in segments]
    samples = []
    t = 0.0
    previous_speed = 0.0
    noise = 0.0
    rho = math.exp(-dt / 0.1)  # AR(1) correlation over 0.1 s
    spike_left, spike_amp = 0, 0.0
    for index, (speed, duration) in enumerate(segments):
        t0 = t
        steady = torque_hb(mix["tau_y_Pa"], mix["K"], mix["n"], speed)
        jump = steady - (torque_hb(mix["tau_y_Pa"], mix["K"], mix["n"], previous_speed)
                         if previous_speed > 0 else 0.0)
        while t < t0 + duration - 1e-9:
            age = t - t0
            if age < ramp_s and index > 0:
                n_now = previous_speed + (speed - previous_speed) * age / ramp_s
            elif age < ramp_s:
                n_now = speed * age / ramp_s
            else:
                n_now = speed
            torque = torque_hb(mix["tau_y_Pa"], mix["K"], mix["n"], max(n_now, 0.0))
            if index == 0:
                # Thixotropic breakdown: +60 % at start, decaying with 4 s.
                torque *= 1.0 + 0.6 * math.exp(-age / 4.0)
            else:
                # Inertia/structure transient after a speed change: the torque overshoots the
                # step by 40 % of the jump and relaxes with 0.6 s.
                torque += 0.4 * jump * math.exp(-age / 0.6)
            noise = rho * noise + math.sqrt(1 - rho * rho) * rng.gauss(0.0, 1.0)
            torque += noise * (0.01 * steady + 0.002)
            # Aggregate hits: Poisson, 0.4 per second (1 per second for the stiff mix E4).
            rate = 1.0 if mix["name"] == "E4" else 0.4
            if spike_left == 0 and rng.random() < rate * dt:
                spike_left = rng.randint(2, 6)
                spike_amp = rng.uniform(0.10, 0.40) * steady
            if spike_left > 0:
                torque += spike_amp
                spike_amp *= 0.7
                spike_left -= 1
            measured_speed = n_now + rng.gauss(0.0, 0.001)
            samples.append((t, measured_speed, torque))
            t += dt
        previous_speed = speed
    return samples


def write(mix, samples, path):
    fmt = mix["fmt"]
    with open(path, "w", encoding="utf-8", newline="\n") as out:
        out.write(f"# concal sample log {mix['name']}: SYNTHETIC, made by data/generate_logs.py\n")
        out.write(f"# {mix['note']}\n")
        out.write(f"# true law: {mix['model']} tau_y = {mix['tau_y_Pa']} Pa, K = {mix['K']} "
                  f"Pa.s^n, n = {mix['n']}; seed geometry D = h = 0.127 m, z = 0.114 m, "
                  f"Dt = 0.38 m\n")
        if fmt == "csv_si":
            out.write("time_s,speed_rps,torque_Nm\n")
            for t, s, q in samples:
                out.write(f"{t:.3f},{s:.5f},{q:.5f}\n")
        elif fmt == "csv_paren":
            out.write("Time (s),Rotational speed (rev/s),Torque (N·m),Temperature (C)\n")
            for t, s, q in samples:
                out.write(f"{t:.3f},{s:.5f},{q:.5f},21.5\n")
        elif fmt == "semicolon_rpm":
            out.write("Time [s];Speed [rpm];Torque [Nm]\n")
            for t, s, q in samples:
                out.write(f"{t:.3f};{s * 60.0:.4f};{q:.5f}\n".replace(".", ","))
        elif fmt == "tab_ms_mNm":
            out.write("time_ms\tspeed_rps\ttorque_mNm\n")
            for t, s, q in samples:
                out.write(f"{t * 1000.0:.1f}\t{s:.5f}\t{q * 1000.0:.2f}\n")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out_dir = os.path.join(here, "logs")
    os.makedirs(out_dir, exist_ok=True)
    truth = {}
    for name, mix in MIXES.items():
        mix["name"] = name
        samples = synthesize(mix)
        write(mix, samples, os.path.join(out_dir, f"{name}.csv"))
        truth[name] = {"file": f"{name}.csv", "model": mix["model"], "tau_y_Pa": mix["tau_y_Pa"],
                       "K_Pasn": mix["K"], "n": mix["n"], "samples": len(samples),
                       "steps_rps": mix["steps"], "breakdown_rps_s": list(mix["breakdown"]),
                       "plateau_torque_Nm": [torque_hb(mix["tau_y_Pa"], mix["K"], mix["n"], s)
                                             for s in mix["steps"]],
                       "note": mix["note"]}
        if mix["model"] == "bingham":
            truth[name]["mu_p_Pas"] = mix["K"]
    with open(os.path.join(out_dir, "truth.json"), "w", encoding="utf-8") as out:
        json.dump(truth, out, indent=2)
        out.write("\n")


if __name__ == "__main__":
    main()
