"""A model's ``<defaults>`` block, as OpenSim 4.6 reads it.

OpenSim registers the objects in ``<Model><defaults>`` before it reads the
model (``Object::updateDefaultObjectsFromXMLNode``), so every component of that
type starts from the default object and its own properties override: a
property the component leaves out takes the value of the model's default, not
OpenSim's built-in one. Tug_of_War's two Thelen muscles leave out their
activation time constants, maximum contraction velocity, tendon and muscle
strains and curve shapes; a ``<defaults>`` Thelen2003Muscle that changes them
must change the motion in musco exactly as in OpenSim.

OpenSim runs in a separate process here: reading such a file also replaces its
process-wide default objects, which would change every model loaded after it in
this test session.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.native, pytest.mark.opensim]

DEFAULTS = """		<defaults>
			<Thelen2003Muscle name="default">
				<activation_time_constant>0.03</activation_time_constant>
				<deactivation_time_constant>0.08</deactivation_time_constant>
				<max_contraction_velocity>7</max_contraction_velocity>
				<FmaxTendonStrain>0.045</FmaxTendonStrain>
				<KshapePassive>5</KshapePassive>
				<max_isometric_force>1</max_isometric_force>
			</Thelen2003Muscle>
		</defaults>
"""

T_END = 1.0


def _with_defaults(src: Path, dst: Path) -> Path:
    text = src.read_text(encoding="utf-8")
    head, sep, rest = text.partition("<Model name=")
    line_end = rest.index("\n") + 1
    dst.write_text(head + sep + rest[:line_end] + DEFAULTS + rest[line_end:], encoding="utf-8")
    return dst


def _opensim_in_subprocess(model: Path, controls: Path, out: Path) -> dict[str, np.ndarray]:
    code = (
        "import json, sys, numpy as np\n"
        "from musco.oracle.opensim_forward import simulate\n"
        "r = simulate(sys.argv[1], sys.argv[2], float(sys.argv[3]), accuracy=1e-10)\n"
        "np.savez(sys.argv[4], time=r.time, states=r.states)\n"
        "open(sys.argv[4] + '.json', 'w').write(json.dumps(list(r.names)))\n"
    )
    subprocess.run([sys.executable, "-c", code, str(model), str(controls), str(T_END), str(out)], check=True,
                   capture_output=True, text=True)
    data = np.load(str(out) + ".npz")
    names = json.loads(Path(str(out) + ".json").read_text())
    return {"time": data["time"], **{n: data["states"][:, i] for i, n in enumerate(names)}}


def test_model_defaults_apply_to_components_as_in_opensim(models_dir: Path, tmp_path: Path) -> None:
    pytest.importorskip("opensim")
    import musco

    src = models_dir / "Tug_of_War" / "Tug_of_War.osim"
    model_path = _with_defaults(src, tmp_path / "tug_of_war_defaults.osim")
    t = np.linspace(0.0, T_END, 101)
    controls = tmp_path / "controls.sto"
    musco.write_sto(controls, t, {"muscle1": 0.5 + 0.4 * np.sin(2 * np.pi * 1.5 * t),
                                  "muscle2": 0.5 + 0.4 * np.sin(2 * np.pi * 2.0 * t + np.pi)}, name="controls")

    ref = _opensim_in_subprocess(model_path, controls, tmp_path / "opensim")
    got = musco.Model.from_osim(model_path).simulate(str(controls), t_end=T_END, accuracy=1e-10)
    plain = musco.Model.from_osim(src).simulate(str(controls), t_end=T_END, accuracy=1e-10)

    block = "/jointset/ground_block/block_tz/value"
    assert block in ref
    np.testing.assert_allclose(got.time, ref["time"], rtol=0, atol=1e-12)
    # The defaults matter: without them the block moves elsewhere by far more
    # than the tolerance (max_isometric_force = 1 is overridden by both muscles).
    assert np.max(np.abs(plain[block] - ref[block])) > 1e-3
    assert np.max(np.abs(got[block] - ref[block])) < 1e-7
    for name in ref:
        if name.endswith("/activation"):
            assert np.max(np.abs(got[name] - ref[name])) < 1e-7, name
        elif name.endswith("/fiber_length"):
            assert np.max(np.abs(got[name] - ref[name]) / np.abs(ref[name])) < 1e-7, name
        elif name.endswith("/value") and "block_t" not in name:
            assert math.degrees(np.max(np.abs(got[name] - ref[name]))) < 1e-5, name


@pytest.mark.parametrize("component, prop", [("Thelen2003Muscle", "bogus_strain"), ("CoordinateActuator", "bogus_gain")])
def test_unknown_property_in_model_defaults_is_an_error_naming_it(models_dir: Path, tmp_path: Path, component: str,
                                                                   prop: str) -> None:
    """A default object's property that musco does not know would act on
    every component of that type that leaves it out: an error naming the
    file, the default object and the property, like one on the component."""
    import musco

    src = models_dir / ("Tug_of_War/Tug_of_War.osim" if component.startswith("Thelen") else "DoublePendulum/double_pendulum.osim")
    text = src.read_text(encoding="utf-8")
    head, sep, rest = text.partition("<Model name=")
    i = rest.index("\n") + 1
    block = f"<defaults><{component} name=\"default\"><{prop}>1</{prop}></{component}></defaults>\n"
    bad = tmp_path / "bad_defaults.osim"
    bad.write_text(head + sep + rest[:i] + block + rest[i:], encoding="utf-8")
    with pytest.raises(musco.ModelError, match=prop) as ei:
        musco.Model.from_osim(bad)
    assert "bad_defaults.osim" in str(ei.value)
