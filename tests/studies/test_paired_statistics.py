"""Issue 23, item 1: controllers compared case by case (washsim3d.analysis.paired), on
constructed ensembles whose paired difference is known, and through ``evaluate``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import EXPERIMENTS
from scipy.stats import binomtest, wilcoxon

from washsim3d import cli
from washsim3d.analysis import paired

TINY = str(EXPERIMENTS / "ensembles" / "tiny.toml")


def _rows(label: str, walks: np.ndarray, *, amplitude: float = 0.02, strikes: int = 0) -> list[dict]:
    return [
        {
            "controller": label,
            "case": i,
            "status": "ok",
            "walk_m": float(w),
            "max_tub_amplitude_m": amplitude,
            "strike_count": strikes,
            "f_ver_spin_n": 300.0,
        }
        for i, w in enumerate(walks)
    ]


def _chaotic_walks(rng: np.random.Generator, n: int) -> np.ndarray:
    # a walk spread like the ensembles' (lognormal: most cases a few mm, a tail of tens)
    return rng.lognormal(mean=np.log(5e-3), sigma=1.0, size=n)


def test_a_controller_equal_to_the_reference_is_rarely_called_different():
    # Reference: under the null (the other controller's walk per case = the reference's times an
    # independent, median-1 factor: the same distribution, paired), a 95 % interval excludes 0 in
    # about 5 % of ensembles. 200 constructed ensembles of 32 cases; the percentile bootstrap of
    # a p90 over 32 cases is not exact, so the bound is 10 % (the binomial SD at 5 % is 1.5 %).
    rng = np.random.default_rng(2301)
    wrong = 0
    trials = 200
    for _ in range(trials):
        ref = _chaotic_walks(rng, 32)
        other = ref * rng.lognormal(0.0, 0.3, size=32)
        result = paired.paired(_rows("ref", ref) + _rows("same", other), "ref")[0]
        wrong += result["verdict"]["walk_p90_diff_m"] != "no detectable difference"
    assert wrong / trials <= 0.10


def test_an_effect_that_a_setup_keeps_or_shifts_is_measured_by_its_change():
    # Constructed: a controller that lowers every case's walk by 5 mm, in setup A and in
    # setup B (every walk scaled by 1.13 and scattered case by case, as a coarser step does).
    # The p90 effect is then -5 mm in both setups exactly (a shift of every case moves the
    # p90 by the shift), so the change is 0 with the interval [0, 0]. A controller whose
    # effect grows by 3 mm in B gives a change of +3 mm exactly, in every resample.
    rng = np.random.default_rng(2307)
    a_ref = _chaotic_walks(rng, 64) + 0.01
    b_ref = a_ref * 1.13 * rng.lognormal(0.0, 0.1, size=64)
    p90 = lambda x, axis=-1: np.percentile(x, 90, axis=axis)  # noqa: E731
    same = paired.effect_change_interval((a_ref, a_ref - 0.005, b_ref, b_ref - 0.005), p90)
    assert same[0] == pytest.approx(0.0, abs=1e-12)
    assert same[1] == pytest.approx([0.0, 0.0], abs=1e-12)
    grows = paired.effect_change_interval((a_ref, a_ref - 0.005, b_ref, b_ref - 0.002), p90)
    assert grows[0] == pytest.approx(0.003, abs=1e-12)
    assert grows[1] == pytest.approx([0.003, 0.003], abs=1e-12)
    # an effect that only one setup has (a 20 % cut of every walk in B): the change is the
    # p90 of B's cut, and its interval excludes 0
    cut = paired.effect_change_interval((a_ref, a_ref, b_ref, 0.8 * b_ref), p90)
    assert cut[0] == pytest.approx(-0.2 * p90(b_ref), rel=1e-9)
    assert cut[1][1] < 0


def test_a_fixed_shift_is_better_with_the_shift_inside_its_interval():
    # Every case 5 mm less (and amplitude 1 mm less): the p90 and median differences are
    # exactly -5 mm whatever the resample, so the interval is [-5, -5] mm; every case
    # improved, so the sign test's p is 2 x 0.5^32 (exact, two-sided).
    rng = np.random.default_rng(2302)
    ref = _chaotic_walks(rng, 32) + 0.01
    rows = _rows("ref", ref) + _rows("shifted", ref - 0.005, amplitude=0.019)
    result = paired.paired(rows, "ref")[0]
    assert result["paired_cases"] == 32
    assert result["walk_p90_diff_m"] == pytest.approx(-0.005, abs=1e-12)
    low, high = result["walk_p90_diff_ci_m"]
    assert low <= -0.005 + 1e-12 and high >= -0.005 - 1e-12 and high < 0
    assert result["verdict"]["walk_p90_diff_m"] == "better"
    assert result["verdict"]["walk_median_diff_m"] == "better"
    assert result["verdict"]["peak_amplitude_p90_diff_m"] == "better"
    assert result["verdict"]["strikes_mean_diff"] == "no detectable difference"  # both 0
    assert result["improved_fraction"] == 1.0
    assert result["sign_test_p"] == pytest.approx(2 * 0.5**32, rel=1e-9)


def test_a_worse_controller_is_worse_and_the_tests_are_scipys():
    # Every case 40 % more walk plus noise: worse; the sign and Wilcoxon p-values are scipy's
    # on the per-case differences (the same call, so equal to round-off).
    rng = np.random.default_rng(2303)
    ref = _chaotic_walks(rng, 40)
    other = ref * 1.4 + rng.normal(0.0, 1e-4, size=40)
    result = paired.paired(_rows("ref", ref) + _rows("worse", other), "ref")[0]
    assert result["verdict"]["walk_p90_diff_m"] == "worse"
    d = other - ref
    lower, higher = int(np.sum(d < 0)), int(np.sum(d > 0))
    assert result["sign_test_p"] == pytest.approx(binomtest(lower, lower + higher, 0.5).pvalue)
    assert result["wilcoxon_p"] == pytest.approx(wilcoxon(d).pvalue)


def test_only_the_cases_both_finished_are_paired():
    rng = np.random.default_rng(2304)
    ref = _chaotic_walks(rng, 10)
    rows = _rows("ref", ref) + _rows("other", ref * 0.5)
    rows[-1]["status"] = "diverged"  # the other's last case stopped
    result = paired.paired(rows, "ref")[0]
    assert result["paired_cases"] == 9


@pytest.mark.system
def test_evaluate_pairs_every_controller_with_the_reference(tmp_path, capsys):
    # The reference runs even where --controllers does not name it, comes first, and every
    # other controller's JSON row has the paired keys the issue names.
    argv = [
        "evaluate", "--ensemble", TINY, "--controllers", "skyhook_on_off",
        "--reference", "passive", "--workers", "1", "--out", str(tmp_path / "ev"), "--json",
    ]  # fmt: skip
    assert cli.main(argv) == 0
    stats = json.loads(capsys.readouterr().out)
    assert [s["controller"] for s in stats] == ["passive", "skyhook_on_off"]
    other = stats[1]
    for key in (
        "reference", "paired_cases", "walk_p90_diff_m", "walk_p90_diff_ci_m", "improved_fraction",
        "sign_test_p", "wilcoxon_p", "verdict",
    ):  # fmt: skip
        assert key in other
    assert other["reference"] == "passive" and other["paired_cases"] == 2
    assert set(other["verdict"].values()) <= {*paired.VERDICTS, None}


def _fake_run(walk_of: dict[str, object]):  # noqa: ANN202
    """A stand-in for evaluate.run_entries: every entry on every case of the ensemble, its walk
    ``walk_of[label](case index)`` (the loop, not the physics, is under test)."""

    def run(ensemble, entries, out):  # noqa: ANN001, ANN202
        rows = []
        for e in entries:
            walks = np.array([walk_of[e.label](c.index) for c in ensemble.cases])
            rows += [
                dict(r, case=c.index) for r, c in zip(_rows(e.label, walks), ensemble.cases, strict=True)
            ]
        return rows

    return run


def _chaos(i: int) -> float:
    return float(np.random.default_rng([2310, i]).lognormal(np.log(5e-3), 1.0))


def _noise(i: int) -> float:
    return float(np.random.default_rng([2311, i]).lognormal(0.0, 0.5))


def _jitter(i: int) -> float:
    return float(np.random.default_rng([2312, i]).normal())


@pytest.mark.parametrize(
    ("other", "reason"),
    [
        (lambda i: _chaos(i) - 0.004, "excludes zero"),  # every case 4 mm less
        (lambda i: _chaos(i) * (1 + 1e-3 * _jitter(i)), "resolution"),  # the same walk, +-0.1 %
        (lambda i: _chaos(i) * _noise(i), "max cases"),  # the same distribution, paired noise
    ],
)
def test_auto_cases_stop_for_each_of_their_three_reasons(tmp_path, other, reason):
    # washsim3d.studies.sequential on the tiny ensemble's cases (drawn as for a run), batches of
    # 4 up to 12 cases: a shift is answered (its interval excludes 0), an equal controller with
    # a tiny paired noise narrows below the 5 mm resolution, and a noisy equal one reaches the
    # cap. The per-look confidence is Bonferroni over the 3 planned looks: 1 - 0.05 / 3.
    from washsim3d.studies import sequential

    result = sequential.run_auto(
        TINY,
        "skyhook_on_off",  # a kind without a design step: the loop is under test
        "passive",
        tmp_path,
        batch=4,
        max_cases=12,
        run=_fake_run({"passive": _chaos, "skyhook_on_off": other}),
    )
    (r,) = result["paired"]
    assert r["stopped"] == reason
    assert result["confidence"] == pytest.approx(1 - 0.05 / 3)
    if reason == "max cases":
        assert r["stopped_at_cases"] == 12 and len({row["case"] for row in result["rows"]}) == 12
    else:
        assert r["stopped_at_cases"] < 12


def test_auto_cases_refuse_a_plan_that_cannot_run(run_cli):
    bad = run_cli(
        "evaluate", "--ensemble", TINY, "--cases", "auto", "--batch", "1",
    )  # fmt: skip
    assert bad.returncode == 2
    assert "--batch" in bad.stderr and "Traceback" not in bad.stderr
