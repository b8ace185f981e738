#!/usr/bin/env python3
"""Per-trial rerun of `seisig identify` on the campaign's records (my reconstruction: noise added by
`seisig signal --noise N0 --seed noise_seed`, N0 = ms/(10 B) from the noise-free record, B from a 1 s
Welch), to break the observed rates down by speed and offset beside the CRBs.
Run: nice -n 10 python3 rerun_identify.py leopard1 light_tracked   (about 3 s per trial on a loaded box)
Appends to identify_rerun.jsonl (skips trials done)."""
import json, os, subprocess, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import crbcore as cc

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "identify_rerun.jsonl")


def trials():
    for line in open(os.path.join(HERE, "trials.csv")).read().splitlines()[1:]:
        p = line.split(",")
        yield int(p[0]), int(p[2]), float(p[3]), float(p[4])


done = set()
if os.path.exists(OUT):
    for l in open(OUT):
        r = json.loads(l); done.add((r["vehicle"], r["trial"]))
for veh in sys.argv[1:]:
    for t, seed, V, d in trials():
        if (veh, t) in done:
            continue
        tr = cc.Trial(veh, V, d)
        s = tr.campaign_record()
        sigma2, N0, B, ms = cc.noise_sigma2(s, tr.fs)
        rec = os.path.join(cc.TMP, "noisy.csv"); js = os.path.join(cc.TMP, "id.json")
        subprocess.run([cc.SEISIG, "signal", "--vehicle", cc.VEHICLES[veh], "--ground", "sand", "--rayleigh", "exact",
                        "--offset", repr(d), "--speed", repr(V), "--from", repr(-tr.X), "--to", repr(tr.X),
                        "--sample-rate", repr(tr.fs), "--noise", repr(float(N0)), "--seed", str(seed), "--csv", rec],
                       check=True, capture_output=True)
        if os.path.exists(js):
            os.remove(js)
        p = subprocess.run([cc.SEISIG, "identify", rec, "--json", js], capture_output=True, text=True)
        r = {"vehicle": veh, "trial": t, "V": V, "d": d, "ftr": tr.ftr, "a": tr.pitch, "rc": p.returncode}
        if os.path.exists(js):
            j = json.load(open(js))
            r["ftr_est"] = (j.get("track_hz") or {}).get("value")
            pb = j.get("pass_by")
            if pb:
                r["V_est"] = pb["speed_m_s"]["value"]; r["a_est"] = pb["pitch_m"]["value"]; r["d_est"] = pb["offset_m"]["value"]
                r["sV_fit"] = pb["speed_m_s"]["uncertainty"]
        with open(OUT, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(r, flush=True)
