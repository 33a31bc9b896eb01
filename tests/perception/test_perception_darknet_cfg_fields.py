"""DarknetNetwork keeps what adroc reads; a malformed [net] letter_box is still refused."""

from __future__ import annotations

import pytest

from adroc.errors import InputError
from adroc.perception.darknet_cfg import analyse_cfg

CFG = "[net]\nwidth=32\nheight=32\nchannels=3\n{extra}\n[maxpool]\nsize=2\nstride=2\n"


def test_a_malformed_letter_box_is_refused_naming_it(tmp_path):
    path = tmp_path / "bad.cfg"
    path.write_text(CFG.format(extra="letter_box=yes"), encoding="utf-8")
    with pytest.raises(InputError, match="letter_box='yes' is not an integer"):
        analyse_cfg(path)


@pytest.mark.parametrize("extra", ["", "letter_box=1", "letter_box=0"])
def test_a_well_formed_or_absent_letter_box_is_accepted(tmp_path, extra):
    path = tmp_path / "ok.cfg"
    path.write_text(CFG.format(extra=extra), encoding="utf-8")
    net = analyse_cfg(path)
    assert (net.width_px, net.height_px, net.channels, net.classes) == (32, 32, 3, 0)
    assert [layer.out_shape for layer in net.layers] == [(3, 16, 16)]
