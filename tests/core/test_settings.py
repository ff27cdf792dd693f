import pytest

from fdtool import ConfigError, Settings


def test_defaults_and_hash_stable():
    a, b = Settings(), Settings.from_toml(None)
    assert a == b and a.hash() == b.hash()
    assert Settings.from_dict({}, overrides={"estimation.methods": ["ee"]}).hash() != a.hash()


def test_from_toml_with_overrides(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[maneuvers]\nwindow_s = 6\nband_hz = [0.2, 2.0]\n[estimation]\nmethods = ["fd"]\n')
    s = Settings.from_toml(p, overrides={"maneuvers.window_s": 3.0})
    assert s.maneuvers.window_s == 3.0
    assert s.maneuvers.band_hz == (0.2, 2.0)
    assert s.estimation.methods == ("fd",)


@pytest.mark.parametrize("text,msg", [
    ("[maneuvers]\nwindow = 6\n", r"\[maneuvers\]: unknown key\(s\) window"),
    ("[maneuver]\nwindow_s = 6\n", "unknown section"),
    ("[maneuvers]\nwindow_s = 'long'\n", "window_s = 'long' is not a valid float"),
    ("[maneuvers]\nband_hz = [1.0]\n", "band_hz"),
])
def test_bad_settings_are_named(tmp_path, text, msg):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=msg):
        Settings.from_toml(p)
