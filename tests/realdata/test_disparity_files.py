"""Disparity files as users have them (issue 27, item 1): KITTI 2015 16-bit PNGs beside PFM, the MiddEval3
layout, and Middlebury's occlusion mask with statistics of the non-occluded pixels apart."""

import numpy as np
import pytest

from stereo_uq.realdata.datasets import (read_disparity, read_middlebury, read_occlusion_mask, write_kitti_disparity,
                                         write_pfm)


def test_a_kitti_png_round_trips_to_a_256th_of_a_pixel(tmp_path):
    rng = np.random.default_rng(3)
    d = rng.uniform(0.5, 200, (40, 70))
    d[5:9] = np.nan  # no ground truth
    write_kitti_disparity(tmp_path / "d.png", d)
    back = read_disparity(tmp_path / "d.png")
    assert np.isnan(back[5:9]).all() and np.isfinite(back[10:]).all()
    np.testing.assert_allclose(back[10:], d[10:], atol=0.5 / 256 + 1e-12)


def test_an_8_bit_png_is_refused_naming_why(tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "d8.png", np.full((4, 4), 30, np.uint8))
    with pytest.raises(ValueError, match="16-bit.*8-bit image holds no sub-pixel disparity"):
        read_disparity(tmp_path / "d8.png")


def test_the_middeval3_layout_is_read(tmp_path):
    import imageio.v3 as iio

    from stereo_uq.realdata.datasets import motorcycle

    p = motorcycle()
    folder = tmp_path / "Motorcycle"
    folder.mkdir()
    for name, img in (("im0.png", p.left), ("im1.png", p.right)):
        iio.imwrite(folder / name, np.clip(img * 255, 0, 255).astype(np.uint8))
    write_pfm(folder / "disp0GT.pfm", np.where(np.isfinite(p.disparity_px), p.disparity_px, np.inf))
    (folder / "calib.txt").write_text(f"cam0=[{p.focal_px} 0 {p.cx}; 0 {p.focal_px} {p.cy}; 0 0 1]\n"
                                      f"cam1=[{p.focal_px} 0 {p.cx + p.doffs_px}; 0 {p.focal_px} {p.cy}; 0 0 1]\n"
                                      f"doffs={p.doffs_px}\nbaseline={1000 * p.baseline_m}\nwidth={p.left.shape[1]}\n"
                                      f"height={p.left.shape[0]}\n")
    got = read_middlebury(folder)
    np.testing.assert_allclose(got.disparity_px, p.disparity_px.astype(np.float32), equal_nan=True)
    assert got.focal_px == pytest.approx(p.focal_px) and got.baseline_m == pytest.approx(p.baseline_m)


def test_the_mask_gives_non_occluded_statistics_apart(tmp_path, capsys):
    import imageio.v3 as iio

    from stereo_uq.cli.main import main

    rng = np.random.default_rng(4)
    truth = 20 + 0.1 * np.arange(80)[None, :] + np.zeros((50, 1))
    mine = truth + rng.normal(0, 0.2, truth.shape)
    mask = np.full(truth.shape, 255, np.uint8)
    mask[:, :10] = 128  # occluded: a matcher's worst pixels
    mine[:, :10] += rng.normal(0, 5, (50, 10))
    write_pfm(tmp_path / "gt.pfm", truth)
    write_kitti_disparity(tmp_path / "mine.png", mine)
    iio.imwrite(tmp_path / "mask0nocc.png", mask)
    assert read_occlusion_mask(tmp_path / "mask0nocc.png")[0, 0] == "occluded"
    assert main(["noise", "--disparity", str(tmp_path / "mine.png"), "--truth", str(tmp_path / "gt.pfm"), "--mask",
                 str(tmp_path / "mask0nocc.png")]) == 0
    out = capsys.readouterr().out
    all_px, nonocc = out.split(f"non-occluded pixels only (occlusion from {tmp_path / 'mask0nocc.png'}):")
    std = lambda text: float(text.split("plain std ")[1].split()[0])  # noqa: E731
    assert std(nonocc) == pytest.approx(0.2, rel=0.1) and std(all_px) > 1.0
    assert int(nonocc.split("\n")[1].split()[0]) == 50 * 70
