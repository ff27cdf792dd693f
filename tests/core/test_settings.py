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


# -- limits (issue 13: settings-driven sizes bounded when settings load) ------------------------------------


@pytest.mark.parametrize("override, msg", [
    ({"estimation.freq_step_hz": 1e-7}, r"freq_step_hz = 1e-07 must be a finite number in \[1e-06, 1000\] Hz"),
    ({"estimation.freq_step_hz": 1e-5}, r"19000\d frequencies from 0.1 to 2 Hz, more than 10000"),
    ({"estimation.freq_max_hz": 0.05}, "freq_max_hz = 0.05 must be above freq_min_hz"),
    ({"compat.max_segments": float("inf")}, "max_segments = inf is not a valid int"),
    ({"compat.max_segments": 10 ** 400}, r"max_segments = 10+\.\.\. is not a valid int"),
    ({"compat.max_iter": 0}, "max_iter"),
    ({"compat.tol": float("nan")}, "tol = nan"),
    ({"report.dpi": 10 ** 6}, "dpi = 1000000"),
    ({"maneuvers.step_s": 1e-9}, "step_s"),
    ({"maneuvers.step_s": 0.01}, "400 steps per window"),
    ({"maneuvers.trim_s": 1e300}, "trim_s"),
    ({"maneuvers.step_s": 5.0}, "step_s = 5.0 must not exceed window_s"),
    ({"maneuvers.snr_usable": 20.0}, "snr_usable"),
    ({"maneuvers.band_hz": [3.0, 1.0]}, "band_hz"),
    ({"maneuvers.segments": [[5.0, 2.0]]}, "segments"),
    ({"resample.rate_hz": float("nan")}, "rate_hz = nan"),
    ({"resample.method": "spline"}, "method = 'spline' must be one of"),
    ({"estimation.methods": []}, "methods = \\[\\] must be one or more of"),
    ({"estimation.methods": ["ee", "ml"]}, "methods"),
    ({"estimation.cov_type": "robust"}, "cov_type"),
    ({"estimation.confidence": 1.0}, "confidence"),
    ({"estimation.free_response_s": -1.0}, "free_response_s"),
])
def test_settings_out_of_range_are_one_line_errors(override, msg) -> None:  # noqa: ANN001
    with pytest.raises(ConfigError, match=msg) as e:
        Settings.from_toml(None, override)
    assert "\n" not in str(e.value) and len(str(e.value)) < 300


def test_settings_in_code_validated_before_use() -> None:
    import dataclasses

    from fdtool.settings import EstimationSettings

    bad = Settings().replace(estimation=EstimationSettings(freq_step_hz=1e-9))
    with pytest.raises(ConfigError, match=r"settings: estimation.freq_step_hz = 1e-09"):
        bad.validate()
    assert Settings().validate() == Settings()
    assert dataclasses.replace(Settings()).validate().hash() == Settings().hash()


def test_every_shipped_settings_file_is_within_limits(configs_dir) -> None:  # noqa: ANN001
    n = 0
    for p in sorted(configs_dir.glob("*.toml")):
        try:
            s = Settings.from_toml(p)
        except ConfigError as e:
            if "unknown section" in str(e):  # an aircraft config
                continue
            raise
        assert s.validate() is s
        n += 1
    assert n >= 1


def test_limits_admit_the_defaults_with_room() -> None:
    from fdtool.settings import MAX_FREQUENCIES, MAX_TRIM_STEPS, MAX_WINDOW_STEPS

    d = Settings()
    es, ms = d.estimation, d.maneuvers
    assert (es.freq_max_hz - es.freq_min_hz) / es.freq_step_hz * 10 < MAX_FREQUENCIES
    assert ms.window_s / ms.step_s * 10 < MAX_WINDOW_STEPS and ms.trim_s / ms.step_s * 5 < MAX_TRIM_STEPS
