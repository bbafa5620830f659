"""The crash matrix's table from a pytest JUnit XML file (see run.sh)."""

import sys
import xml.etree.ElementTree as ET

print("| what died | when | signal | still after | bringup exit | MCAP up to the fault |")
print("|---|---|---|---|---|---|")
for case in ET.parse(sys.argv[1]).getroot().iter("testcase"):
    name = case.get("name", "")
    if "[" not in name:
        continue
    props = {p.get("name"): p.get("value") for p in case.iter("property")}
    parts = name.split("[")[1].rstrip("]").split("-")
    victim, when, sig = (parts if len(parts) == 3 else ["driver", *parts])
    stop = props.get("crash_stop_s", "?")
    stop = stop if stop in ("gone", "None", "?") else f"{1000 * float(stop):.0f} ms"
    if stop == "gone":
        stop = "- (the simulated robot died with it)"
    ok = "FAILED " if case.find("failure") is not None else ""
    print(f"| {ok}{victim} | {when} | {sig} | {stop} | {props.get('crash_exit')} | "
          f"decodes: {props.get('crash_mcap')} |")
