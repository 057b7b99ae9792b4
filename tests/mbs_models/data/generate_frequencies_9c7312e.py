"""Frequencies of the linear model at commit 9c7312e (before thread phasing, load share,
compliance location and flank arrangement existed): the regression reference of
tests/mbs_models/test_physics_options.py."""
import json
from mbs_models import PRSADesign
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.presets import get_preset
d = PRSADesign()
cases = {
    "study": get_preset("study").options,
    "study-calibrated": get_preset("study-calibrated").options,
    "study-calibrated-support": get_preset("study-calibrated-support").options,
    "study-calibrated/roller": get_preset("study-calibrated").options_for("roller"),
    "study-calibrated/roller/rigid-nut": get_preset("study-calibrated").options_for("roller", nut="rigid"),
    "study-calibrated/roller/lumped:15": get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15),
}
out = {"commit": "9c7312e", "modes": 12, "frequencies_hz": {}}
for name, options in cases.items():
    out["frequencies_hz"][name] = [float(f) for f in solve_modes(build_linear_model(d, options), 12).frequencies_hz]
print(json.dumps(out, indent=1))
