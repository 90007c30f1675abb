import numpy as np
import pytest

from fagl_bench.norms import DEG_NORMS, MEDIAN
from fagl_bench.quality import adg, adg_hat, binarize, deg, deg_from_binary, feedback, jaw_region, tolerance
from fagl_bench.sim.camera import Capture, median_filtered
from fagl_bench.types import Deg

C = tolerance(3, 1.0)


def test_tolerance_set_and_its_scaling():
    assert pytest.approx((0.0, 0.25, 0.5, 0.75)) == C
    assert tolerance(3, 0.5) == pytest.approx((0.0, 0.125, 0.25, 0.375))
    assert tolerance(3, 2.0) == pytest.approx((0.0, 0.5, 1.0, 1.5))
    assert tolerance(3, 1.0, "figure") == pytest.approx((0.2, 0.4, 0.6, 0.8))
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError):
            tolerance(3, bad)
    with pytest.raises(ValueError):
        tolerance(3, 1.0, "stairs")


@pytest.mark.parametrize(
    "p,expected",
    [
        (0.0, 1.0),  # 0 <= P <= c_0
        (1e-9, 0.75),  # c_0 < P <= c_1
        (0.25, 0.75),
        (0.25 + 1e-9, 0.5),  # c_1 < P <= c_2
        (0.5, 0.5),
        (0.5 + 1e-9, 0.25),  # c_2 < P <= c_3
        (0.75, 0.25),
        (0.75 + 1e-9, 0.0),  # beyond c_n: 0 (the paper leaves it open)
        (1.0, 0.0),
    ],
)
def test_discrete_adg_at_every_interval_boundary(p, expected):
    assert adg_hat(p, C) == pytest.approx(expected)


def test_figure_staircase_starts_above_zero():
    c = tolerance(3, 1.0, "figure")
    assert adg_hat(0.2, c) == 1.0 and adg_hat(0.2001, c) == pytest.approx(0.6)
    assert adg_hat(0.8, c) == pytest.approx(0.2) and adg_hat(0.81, c) == 0.0


@pytest.mark.parametrize(
    "g,p,expected",
    [
        (False, 0.0, 0.0),  # a failed grasp gets nothing, however clean
        (False, 0.9, 0.0),
        (True, 0.75, 0.5),  # A = 1 - c_n exactly: the secondary reward e
        (True, 0.9, 0.5),  # A below 1 - c_n: e
        (True, 0.0, 2.0),  # r + A_hat with A_hat = 1
        (True, 0.1, 1.75),
        (True, 0.6, 1.25),
    ],
)
def test_feedback_covers_each_branch_of_eq9(g, p, expected):
    a = adg(p)
    assert feedback(g, a, adg_hat(p, C), C) == pytest.approx(expected)


def test_feedback_with_a_tightened_tolerance():
    c = tolerance(3, 0.5)  # c_n = 0.375
    assert feedback(True, adg(0.4), adg_hat(0.4, c), c) == 0.5
    assert feedback(True, adg(0.3), adg_hat(0.3, c), c) == pytest.approx(1.0 + 0.625)


def test_deg_of_a_synthetic_pair_with_a_known_flipped_count():
    before = np.zeros((224, 224), bool)
    before[50:60, 50:60] = True
    after = np.zeros_like(before)
    after[50:60, 53:63] = True  # shifted 3 px: 30 cells vacated, 30 newly covered
    p = deg_from_binary(before, after)
    assert p.changed == 60 and p.changed_tol == 2 * 10 * 2  # the tolerance forgives one cell of each band
    assert p.value("hw") == pytest.approx(60 / (224 * 224))
    assert p.value("union") == pytest.approx(60 / 130)
    assert p.value("union-tol") == pytest.approx(40 / 130)
    same = deg_from_binary(before, before)
    assert all(same.value(norm) == 0.0 for norm in DEG_NORMS if not norm.endswith(MEDIAN))
    assert all(np.isnan(same.value(norm)) for norm in DEG_NORMS if norm.endswith(MEDIAN))  # not measured


def test_the_median_twins_divide_the_filtered_frames_counts():
    filtered = Deg(changed=30, changed_tol=12, size=224 * 224, union=200, footprint=40, changed_tol2=6)
    p = Deg(changed=90, changed_tol=70, size=224 * 224, union=180, footprint=50, changed_tol2=45, median=filtered)
    assert p.value("local-tol2") == pytest.approx(45 / 50)  # the unfiltered counts
    assert p.value("local-tol2-med") == pytest.approx(6 / 40)  # the filtered part's own footprint
    assert p.value("union-tol2-med") == pytest.approx(6 / 200)
    assert p.value("hw-tol2-med") == pytest.approx(6 / (224 * 224))


def test_the_median_filter_removes_a_spike_keeps_a_step_and_keeps_no_reading_unread():
    depth = np.full((20, 20), 0.50, np.float32)
    depth[:, 10:] = 0.60  # a step between columns 9 and 10
    depth[5, 4] = 0.45  # a 5 cm spike on one pixel
    depth[15, 15] = np.inf  # no reading
    frame = Capture(rgb=np.zeros((20, 20, 3), np.uint8), depth=depth, body=np.zeros((20, 20), np.int32))
    smooth = median_filtered(frame, 5).depth
    assert smooth[5, 4] == pytest.approx(0.50)  # 24 of its 25 neighbours read 0.50
    # beside the step, 15 of a window's 25 pixels lie on the pixel's own side: the edge stays put
    assert smooth[8, 9] == pytest.approx(0.50) and smooth[8, 10] == pytest.approx(0.60)
    assert np.isinf(smooth[15, 15]) and smooth[15, 14] == pytest.approx(0.60)


def color_image(mask: np.ndarray, part=(160, 160, 165), tray=(33, 33, 38)) -> np.ndarray:
    image = np.empty((*mask.shape, 3), np.uint8)
    image[:] = tray
    image[mask] = part
    return image


def test_otsu_matches_a_hand_threshold():
    rng = np.random.default_rng(0)
    mask = np.zeros((224, 224), bool)
    mask[30:90, 40:120] = True
    mask[150:200, 100:140] = True
    gray = np.where(mask, 180, 40) + rng.integers(-15, 16, size=mask.shape)
    image = np.repeat(gray[..., None], 3, axis=2).astype(np.uint8)
    by_hand = gray > 110  # anywhere between the two modes
    assert (binarize(image) == by_hand).all()


def test_otsu_splits_above_its_floor_where_the_histogram_says_so():
    # three gray levels: tray 40 (40000 cells), a dim patch 90 (2000), bright parts 200 (8176).
    # Between-class variance w0 w1 (mu1 - mu0)^2: {40} | {90, 200}: 0.797 * 0.203 * 138.4^2 = 3096;
    # {40, 90} | {200}: 0.837 * 0.163 * 157.6^2 = 3389, the larger: Otsu's threshold is 90, above the
    # floor of 60, so the dim patch is background (a threshold at the floor alone would keep it)
    gray = np.full((224, 224), 40)
    gray[:20, :100] = 90
    gray[100 : 100 + 8176 // 112, 56:168] = 200
    assert ((gray == 90).sum(), (gray == 200).sum()) == (2000, 8176)
    image = np.repeat(gray[..., None], 3, axis=2).astype(np.uint8)
    assert (binarize(image) == (gray == 200)).all()


def test_otsus_floor_lies_between_the_brightest_tray_and_the_darkest_part():
    # black shadows 0 (4480 cells), the tray at its brightest 44 (45296), one dark part 86 (400).
    # {0} | {44, 86}: 0.0893 * 0.9107 * 44.37^2 = 160.1 beats {0, 44} | {86}: 16.7, so Otsu splits
    # the shadows from the rest (threshold 0) and the floor decides: any floor in [44, 86) keeps
    # the part and nothing else; at 40 the tray turns foreground, at 90 the part is lost
    gray = np.full((224, 224), 44)
    gray[:20] = 0
    gray[100:120, 100:120] = 86
    image = np.repeat(gray[..., None], 3, axis=2).astype(np.uint8)
    assert (binarize(image) == (gray == 86)).all()


def test_empty_tray_with_shadows_has_no_foreground():
    mask = np.zeros((224, 224), bool)
    image = color_image(mask)
    image[:20] = 0  # the camera's unseen band is black
    assert not binarize(image).any()


def test_deg_of_color_heightmaps():
    mask = np.zeros((224, 224), bool)
    mask[100:120, 100:130] = True
    moved = np.roll(mask, 5, axis=1)
    depth = np.where(mask, 0.01, 0.0).astype(np.float32)
    jaws = jaw_region(mask.shape, 110, 115, 0.0, 20, 4)  # across the part's middle
    assert deg(color_image(mask), color_image(mask), depth, jaws).value("union") == 0.0
    p = deg(color_image(mask), color_image(moved), depth, jaws)
    assert p.changed == 2 * 20 * 5 and p.value("union") == pytest.approx(200 / (20 * 35))
    assert p.footprint == 20 * 30 and p.value("local") == pytest.approx(200 / 600)
    assert p.value("local-tol") == pytest.approx(2 * 20 * 4 / 600)
