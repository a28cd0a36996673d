"""EMG comparison and report: from an excitation file to report.html; bad inputs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.emg.cli import main as report_main
from workbench.emg.compare import compare, load_excitations, peer_metrics

CYCLE_S, FRAMES = 1.0, 400


def _synthetic(tmp_path, name="synthetic.npz", **changes):
    """Four strides: right foot in stance for the first 40 % of each second; r_gl on
    from 10 % to 30 % of the stride (= 12.5–37.5 % of the normalised cycle)."""
    time = np.arange(FRAMES) * 0.01
    phase = (time % CYCLE_S) / CYCLE_S
    stance = np.stack([phase < 0.4, phase >= 0.5], axis=1)
    excitations = np.zeros((FRAMES, 2))
    excitations[:, 0] = np.where((phase >= 0.1) & (phase < 0.3), 0.8, 0.0)
    arrays = {"time_s": time, "excitations": excitations, "stance": stance,
              "actuator_names": np.array(["r_gl", "r_fdl"])}
    arrays.update(changes)
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


def test_normalised_timing_and_metrics_hand_computed(tmp_path):
    comparison = compare(load_excitations(_synthetic(tmp_path)))
    assert comparison.strides == 2 and comparison.dropped_strides == []  # strikes at 1, 2, 3 s
    mine = comparison.timing[comparison.timing.source == "this model"]
    gl = mine[mine.muscle == "r_gl"]
    # stance (40 % of the stride) becomes 0-50 %: 10 % -> 12.5 %, 30 % -> 37.5 %
    assert gl.onset_pct.iloc[0] == pytest.approx(12.5, abs=1.01)
    assert gl.offset_pct.iloc[0] == pytest.approx(37.5, abs=1.01)
    gatesy = comparison.metrics[(comparison.metrics.model_muscle == "r_gl")
                                & (comparison.metrics.source == "EMG_Gatesy1999_guineafowl_1.0ms")]
    assert 0 < gatesy.jaccard.iloc[0] < 1
    assert "TC" in comparison.unmapped  # only r_gl and r_fdl exist in this file


def test_peer_agreement_is_computed_from_the_reference_alone():
    peers = peer_metrics()
    assert set(peers.simulation) == {"SIM_Rankin2016_RSO", "SIM_Rankin2016_RCMCC"}
    assert peers.jaccard.between(0, 1).all() and len(peers) == 50
    # by hand: GL, RSO 5-35 % against Gatesy's 87.6-33 % (across the cycle's end):
    # overlap 5-33 = 28, union 30 + 45.4 - 28 = 47.4
    row = peers[(peers.reference_muscle == "GL") & (peers.simulation == "SIM_Rankin2016_RSO")
                & (peers.source == "EMG_Gatesy1999_guineafowl_1.0ms")]
    assert row.jaccard.iloc[0] == pytest.approx(28 / 47.4, abs=1e-3)
    # the figure the issues quote for Rankin's static optimisation
    assert peers[peers.simulation == "SIM_Rankin2016_RSO"].jaccard.mean() == pytest.approx(0.44, abs=0.005)


def test_cli_writes_the_whole_report(tmp_path, capsys):
    out = tmp_path / "report"
    assert report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2 strides" in printed and "unmapped: TC -> r_tcf r_tct" in printed
    for name in ("report.html", "timing.csv", "metrics.csv", "figures/timing.png", "figures/timing.pdf"):
        assert (out / name).is_file(), name
    timing = pd.read_csv(out / "timing.csv")
    assert list(timing.columns) == ["muscle", "source", "burst", "onset_pct", "offset_pct"]
    page = (out / "report.html").read_text()
    assert "disagree most" in page and "joint damping not recorded" in page  # an older file


def test_a_labs_raw_emg_joins_the_comparison(tmp_path, capsys):
    rate, seconds = 1000, 4
    time = np.arange(seconds * rate) / rate
    phase = time % 1.0
    noise = np.random.default_rng(1).normal(0, 1, time.size)
    gl = noise * np.where((phase >= 0.1) & (phase < 0.3), 1.0, 0.02)  # the same timing as r_gl
    pd.DataFrame({"time_s": time, "GL": gl}).to_csv(tmp_path / "emg.csv", index=False)
    events = [("strike", t) for t in range(seconds)] + [("toe_off", t + 0.4) for t in range(seconds)]
    pd.DataFrame(events, columns=["event", "time_s"]).to_csv(tmp_path / "events.csv", index=False)
    out = tmp_path / "report"
    code = report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out),
                        "--emg-csv", str(tmp_path / "emg.csv"), "--emg-events",
                        str(tmp_path / "events.csv"), "--emg-name", "EMG_our_lab"])
    assert code == 0, capsys.readouterr().err
    metrics = pd.read_csv(out / "metrics.csv")
    lab = metrics[(metrics.source == "EMG_our_lab") & (metrics.model_muscle == "r_gl")].iloc[0]
    assert lab.jaccard > 0.7 and lab.pearson_r > 0.8 and abs(lab.best_shift_pct) <= 3
    assert "EMG_our_lab" in set(pd.read_csv(out / "timing.csv").source)


def test_a_labs_c3d_file_with_events(tmp_path, capsys):
    import ezc3d

    rate, seconds = 1000, 4
    time = np.arange(seconds * rate) / rate
    noise = np.random.default_rng(2).normal(0, 1, time.size)
    gl = noise * np.where(((time % 1.0) >= 0.1) & ((time % 1.0) < 0.3), 1.0, 0.02)
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [rate]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = ("GL",)
    c3d["data"]["points"] = np.zeros((4, 0, seconds * 100))
    c3d["data"]["analogs"] = gl[None, None, :]
    for second in range(seconds):
        c3d.add_event(time=[0, float(second)], context="Right", label="Foot Strike")
        c3d.add_event(time=[0, second + 0.4], context="Right", label="Foot Off")
        c3d.add_event(time=[0, second + 0.5], context="Left", label="Foot Strike")
    c3d.write(str(tmp_path / "bird.c3d"))
    out = tmp_path / "report"
    code = report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out),
                        "--emg-c3d", str(tmp_path / "bird.c3d"), "--emg-name", "EMG_c3d"])
    assert code == 0, capsys.readouterr().err
    metrics = pd.read_csv(out / "metrics.csv")
    lab = metrics[(metrics.source == "EMG_c3d") & (metrics.model_muscle == "r_gl")].iloc[0]
    assert lab.jaccard > 0.7 and lab.pearson_r > 0.8


def test_several_excitation_files_side_by_side(tmp_path, capsys):
    early = _synthetic(tmp_path, joint_damping=np.zeros(8))
    phase = (np.arange(FRAMES) * 0.01 % CYCLE_S) / CYCLE_S
    late = np.zeros((FRAMES, 2))
    late[:, 0] = np.where((phase >= 0.6) & (phase < 0.8), 0.8, 0.0)  # r_gl in swing
    swing = _synthetic(tmp_path, "swing.npz", excitations=late,
                       joint_damping=np.r_[np.full(6, 5.0), 0.5, 0.5])  # median: 5
    out = tmp_path / "report"
    assert report_main(["--excitations", f"policy={swing}", "--excitations", f"static={early}",
                        "--out", str(out)]) == 0
    timing = pd.read_csv(out / "timing.csv")
    gl = timing[timing.muscle == "r_gl"].set_index("source")
    # swing 60-80 % of the stride -> 50 + (20..40)/60*50 = 66.7..83.3 % of the cycle
    assert gl.loc["policy", "onset_pct"] == pytest.approx(66.7, abs=1.01)
    assert gl.loc["static", "onset_pct"] == pytest.approx(12.5, abs=1.01)
    metrics = pd.read_csv(out / "metrics.csv")
    assert set(metrics.simulation) == {"policy", "static"}
    gatesy = metrics[(metrics.model_muscle == "r_gl")
                     & (metrics.source == "EMG_Gatesy1999_guineafowl_1.0ms")].set_index("simulation")
    assert gatesy.loc["policy", "jaccard"] != gatesy.loc["static", "jaccard"]
    summary = pd.read_csv(out / "summary.csv")
    assert "jaccard (policy)" in summary.columns and "jaccard (static)" in summary.columns
    printed = capsys.readouterr().out
    assert "policy: 2 strides, mean Jaccard" in printed and "static: 2 strides" in printed
    page = (out / "report.html").read_text()  # each source's dynamics, read from its file
    assert "policy: joint damping 5 N m s/rad; static: no joint damping" in page
    assert report_main(["--excitations", f"a={early}", "--excitations", f"a={swing}",
                        "--out", str(tmp_path / "other")]) == 2
    assert "given twice" in capsys.readouterr().err and not (tmp_path / "other").exists()


def test_a_file_without_a_stride_is_left_out_of_a_report_over_several(tmp_path, capsys):
    whole = _synthetic(tmp_path)
    with np.load(whole) as data:  # the first 0.6 s: one strike only
        arrays = {k: (data[k][:60] if k != "actuator_names" else data[k]) for k in data.files}
    short = tmp_path / "short.npz"
    np.savez(short, **arrays)
    out = tmp_path / "report"
    assert report_main(["--excitations", f"fell={short}", "--excitations", f"static={whole}",
                        "--out", str(out)]) == 0
    assert "left out: fell" in capsys.readouterr().out
    assert set(pd.read_csv(out / "metrics.csv").simulation) == {"static"}
    assert "Left out: fell" in (out / "report.html").read_text()
    assert report_main(["--excitations", str(short), "--out", str(tmp_path / "alone")]) == 2
    assert "no complete stride" in capsys.readouterr().err and not (tmp_path / "alone").exists()


def _study(folder, kind="emg", source="SIM_named_like_a_simulation", rows=None):
    """Another study's GL timing (on 10-40 % of the cycle) with its sources.csv; its name
    starts with SIM_ but the sources table says what it is."""
    folder.mkdir()
    pd.DataFrame(rows or [{"muscle": "GL", "source": source, "burst": 1, "onset_pct": 10.0,
                           "offset_pct": 40.0, "touches_start": False, "touches_end": False}]
                 ).to_csv(folder / "turkey.csv", index=False)
    pd.DataFrame([{"source": source, "kind": kind, "label": "turkey EMG (a later study)",
                   "colour": "tab:olive", "reference": "a test"}]).to_csv(folder / "sources.csv",
                                                                          index=False)
    return folder / "turkey.csv"


def test_another_study_is_added_by_data_alone(tmp_path):
    """--reference-timing adds a study with no code: its kind comes from its sources.csv (a
    source named SIM_... counted as measured EMG), its label enters the prose, its colour the
    figure, and its Jaccard with r_gl is the hand value."""
    table = _study(tmp_path / "study")
    out = tmp_path / "report"
    default = "reference_data/emg/rankin2016_fig3_timing.csv"
    assert report_main(["--excitations", str(_synthetic(tmp_path)), "--out", str(out),
                        "--reference-timing", default, "--reference-timing", str(table)]) == 0
    metrics = pd.read_csv(out / "metrics.csv")
    row = metrics[(metrics.source == "SIM_named_like_a_simulation")
                  & (metrics.model_muscle == "r_gl")].iloc[0]
    mine = pd.read_csv(out / "timing.csv").query("source == 'this model' and muscle == 'r_gl'")
    onset, offset = mine.onset_pct.iloc[0], mine.offset_pct.iloc[0]  # about 12.5-37.5
    hand = (min(offset, 40) - max(onset, 10)) / (max(offset, 40) - min(onset, 10))
    assert row.jaccard == pytest.approx(hand, abs=1e-9)
    text = (out / "report.html").read_text()
    from workbench.emg.reference import load_reference

    peers = peer_metrics(*load_reference([default, table]))  # RSO against all three EMG sources
    rso = peers[peers.simulation == "SIM_Rankin2016_RSO"].jaccard.mean()
    assert "turkey EMG (a later study)" in text and f"Rankin et al.&#x27;s RSO {rso:.2f}" in text
    summary = pd.read_csv(out / "summary.csv", index_col=0)
    # measured EMG now includes the new study: GL's mean Jaccard is over three sources
    gl = metrics[(metrics.model_muscle == "r_gl")
                 & metrics.source.isin(["EMG_Gatesy1999_guineafowl_1.0ms",
                                        "EMG_Marsh2004_guineafowl_1.5ms",
                                        "SIM_named_like_a_simulation"])].jaccard.mean()
    assert summary.loc["GL", "jaccard"] == pytest.approx(gl)


def test_a_study_declared_as_simulation_is_not_measured_emg(tmp_path):
    from workbench.emg.reference import load_reference

    table = _study(tmp_path / "study", kind="simulation", source="EMG_named_like_emg")
    timing, sources = load_reference([table])
    comparison = compare(load_excitations(_synthetic(tmp_path)), reference=timing, sources=sources)
    assert comparison.measured() == [] and comparison.emg_metrics().empty
    peers = peer_metrics(timing, sources)
    assert peers.empty  # a simulation with no measured EMG to compare with


def test_the_report_names_sources_by_their_labels_never_their_ids(tmp_path):
    from workbench.emg.cli import main
    from workbench.emg.reference import DATA, load_sources

    sources = load_sources(DATA / "sources.csv")
    assert main(["--excitations", str(_synthetic(tmp_path)), "--out", str(tmp_path / "r")]) == 0
    html = (tmp_path / "r" / "report.html").read_text()
    for source, label in zip(sources.source, sources.label):
        assert source not in html
        assert label.replace("'", "&#x27;") in html or label in html
    for species in set(sources.species):
        assert species in html


def test_the_projects_sources_describe_every_source_in_full():
    from workbench.emg.reference import DATA, SOURCE_DETAILS, load_sources

    sources = load_sources(DATA / "sources.csv")
    assert list(sources.columns[-len(SOURCE_DETAILS):]) == SOURCE_DETAILS
    assert (sources[SOURCE_DETAILS] != "").all().all()
    assert all((DATA / name).is_file() for name in sources.file)


def test_the_figure_legend_shows_labels(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from workbench.emg.compare import compare, load_excitations
    from workbench.emg.reference import DATA, load_sources
    from workbench.emg.report import timing_figure

    shown = []
    original = Figure.legend

    def legend(self, handles, labels, *args, **kwargs):
        shown.extend(labels)
        return original(self, handles, labels, *args, **kwargs)

    monkeypatch.setattr(Figure, "legend", legend)
    timing_figure(compare(load_excitations(_synthetic(tmp_path))), formats=("png",))
    sources = load_sources(DATA / "sources.csv")
    assert set(sources.label) <= set(shown) and not set(sources.source) & set(shown)
