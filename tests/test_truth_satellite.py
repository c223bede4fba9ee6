"""Any satellite as the truth: --truth-satellite on fit and predict."""

import json

from ggfit.cli import main


def _perturbed_satellite(tmp_path, capsys):
    """Table 1 actual with the dipole tripled (m_2 = 1.98e-6 Wb m): a truth the fit has not seen."""
    main(["template", "satellite"])
    text = capsys.readouterr().out.replace("dipole_wb_m = [-1.31e-06, 6.6e-07, -2.27e-06]",
                                           "dipole_wb_m = [-3.93e-06, 1.98e-06, -6.81e-06]")
    assert "1.98e-06" in text
    path = tmp_path / "tripled_dipole.toml"
    path.write_text(text)
    return path


def test_fit_and_predict_take_a_toml_truth(tmp_path, capsys):
    """Case III, seed 5: the fit finds the tripled m_2 within 3 standard errors (the actual's is 0.66e-6,
    47 standard errors away), and predict compares with the same truth (attitude errors below 0.5 deg)."""
    truth = _perturbed_satellite(tmp_path, capsys)
    fit_json = tmp_path / "fit.json"
    assert main(["fit", "--case", "III", "--seed", "5", "--truth-satellite", str(truth), "--json", str(fit_json)]) == 0
    data = json.loads(fit_json.read_text())
    m2, sd = data["parameters"]["m_Wbm"][1], data["stderr"]["m_Wbm"][1]
    assert abs(m2 - 1.98e-6) < 3 * sd < abs(0.66e-6 - 1.98e-6)
    capsys.readouterr()
    assert main(["predict", "--fit", str(fit_json), "--case", "III", "--hours", "4", "--no-bands",
                 "--truth-satellite", str(truth), "--json", "-"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert max(summary["rms_deg"].values()) < 0.5, summary


def test_the_api_takes_the_truth_and_the_variance_the_command_takes(tmp_path, capsys):
    """ggfit.fit(truth=, variance=) is `ggfit fit --truth-satellite --variance`: the same parameters to 1e-12."""
    import ggfit

    truth = _perturbed_satellite(tmp_path, capsys)
    fit_json = tmp_path / "fit.json"
    assert main(["fit", "--case", "III", "--seed", "5", "--count", "40", "--truth-satellite", str(truth),
                 "--variance", "exact", "--no-consider", "--json", str(fit_json)]) == 0
    cli = json.loads(fit_json.read_text())["parameters"]
    api = ggfit.fit("III", seed=5, count=40, truth=str(truth), variance="exact", consider=False)
    assert api.truth_label == str(truth)
    got = [v for values in api.to_json({})["parameters"].values() for v in values]
    want = [v for values in cli.values() for v in values]
    assert len(got) == len(want) == 9
    assert all(abs(g - w) <= 1e-12 * max(abs(w), 1e-300) for g, w in zip(got, want)), (got, want)
    assert ggfit.fit("III", seed=5, count=40, truth=str(truth), consider=False).result.params[7] != api.result.params[7]
