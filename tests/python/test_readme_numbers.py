"""The README's headline numbers of the main job come out of its command (issue #29): the Quick
start's campaign of studies/paper.toml is run, its report read, and every row of the README's
table between <!-- readme-numbers:begin --> and <!-- readme-numbers:end --> compared, with the
report's 4 significant digits."""
import json
import re

from conftest import SOURCE


def _g(x: float) -> str:
    return "%.4g" % x


def _rows() -> dict:
    text = (SOURCE / "README.md").read_text()
    block = text.split("<!-- readme-numbers:begin -->")[1].split("<!-- readme-numbers:end -->")[0]
    rows = {}
    for line in block.strip().splitlines()[2:]:  # the header and its rule
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        assert len(cells) == 2, line
        rows[cells[0].replace("\\|", "|")] = cells[1]
    return rows


def test_the_readme_numbers_are_those_of_the_main_job(cli, tmp_path):
    out = tmp_path / "paper_campaign.h5"
    cli("campaign", SOURCE / "studies" / "paper.toml", "--out", out, "--quiet")
    cli("report", out)
    r = json.loads((tmp_path / "paper_campaign.report.json").read_text())
    m, w = r["metrics"], r["worst_case_search"]
    expected = {
        "samples that ended ok": f"{r['status']['ok']} of {r['done']}",
        "worst sample: max |e| of x_h, y_h [µm], θ_3 [mrad]": ", ".join(
            [_g(1e6 * m["max_abs_e_x_h"]["worst"]), _g(1e6 * m["max_abs_e_y_h"]["worst"]),
             _g(1e3 * m["max_abs_e_theta_3"]["worst"])]),
        "required μ: worst sample; after the worst-case search": "; ".join(
            [_g(m["mu_required"]["worst"]), _g(w["mu_required"]["searched_max"])]),
        "worst sample: min normal force [N]; peak |τ| [N m]": "; ".join(
            [_g(m["min_normal_force"]["worst"]), _g(m["peak_tau"]["worst"])]),
        "realized ν of (20): worst sample; after the search": "; ".join(
            [_g(m["nu_realized"]["worst"]), _g(w["nu_realized"]["searched_max"])]),
    }
    assert _rows() == expected
