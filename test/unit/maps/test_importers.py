import cv2
import numpy as np
import pytest

from npfield_ros1.maps import GridMap, MapError, load_image_map, load_map, load_map_server, load_movingai, resample

GOOD = "type octile\nheight 3\nwidth 4\nmap\n..@.\nG.T.\n@@..\n"


def test_movingai_rows_flipped_and_passability(tmp_path):
    p = tmp_path / "m.map"
    p.write_text(GOOD)
    m = load_movingai(p)
    assert m.shape == (3, 4) and m.resolution == 0.1
    # Row 0 of the file is the top of the picture, i.e. the grid's last row.
    assert m.data[2].tolist() == [0, 0, 100, 0]
    assert m.data[1].tolist() == [0, 0, 100, 0]
    assert m.data[0].tolist() == [100, 100, 0, 0]


@pytest.mark.parametrize(
    "text, msg",
    [
        ("type octile\nheigth 3\nwidth 4\nmap\n....\n....\n....\n", r"m.map:2: bad header"),
        ("type octile\nheight 3\nwidth 4\nmap\n....\n...\n....\n", r"m.map:6: ragged row"),
        ("type octile\nheight 3\nwidth 4\nmap\n....\n..x.\n....\n", r"m.map:6: unknown character\(s\) x"),
        ("type octile\nheight 3\nwidth 4\nmap\n....\n....\n", "height 3 but 2 rows"),
        ("type octile\nheight three\nwidth 4\nmap\n", "integers"),
        ("type octile\nheight 2\nwidth 2\nmap\n@@\n@@\n", "no free space"),
    ],
)
def test_movingai_bad_files(tmp_path, text, msg):
    p = tmp_path / "m.map"
    p.write_text(text)
    with pytest.raises(MapError, match=msg):
        load_movingai(p)


def _write_pgm(path, img):
    assert cv2.imwrite(str(path), img)


def test_map_server_yaml_trinary(tmp_path):
    img = np.full((4, 6), 254, np.uint8)  # white = free
    img[0, :] = 0  # black top row = occupied
    img[3, 0] = 205  # map_server's unknown grey
    _write_pgm(tmp_path / "m.pgm", img)
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    m = load_map_server(tmp_path / "m.yaml")
    assert m.resolution == 0.05 and m.origin == (-1.0, 2.0)
    assert (m.data[3] == 100).all()  # top image row is the last grid row
    assert m.data[0, 0] == -1 and m.data[0, 1] == 0
    r = load_map_server(tmp_path / "m.yaml", target_resolution=0.1)
    assert r.shape == (2, 3) and r.resolution == 0.1
    assert (r.data[1] == 100).all() and r.data[0, 0] == -1 and r.data[0, 2] == 0
    neg = tmp_path / "n.yaml"
    neg.write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    assert (load_map_server(neg).data[3] == 0).all()  # negated: black is free


def test_map_server_bad_yaml(tmp_path):
    _write_pgm(tmp_path / "m.pgm", np.full((4, 4), 254, np.uint8))
    y = tmp_path / "m.yaml"
    y.write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\nfree_thresh: 0.196\n")
    with pytest.raises(MapError, match=r"m.yaml: missing field 'occupied_thresh'"):
        load_map_server(y)
    y.write_text("image: m.pgm\nresolution: 0\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    with pytest.raises(MapError, match="resolution"):
        load_map_server(y)
    y.write_text("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n")
    with pytest.raises(MapError, match="nothere.pgm: image file not found"):
        load_map_server(y)
    y.write_text(": : :\n")
    with pytest.raises(MapError, match="YAML"):
        load_map_server(y)


def test_image_that_is_not_a_map(tmp_path):
    p = tmp_path / "notes.png"
    p.write_text("this is text, not a PNG")
    with pytest.raises(MapError, match="notes.png: not a readable image"):
        load_image_map(p, 0.05)
    black = tmp_path / "black.png"
    _write_pgm(black, np.zeros((10, 10), np.uint8))
    with pytest.raises(MapError, match="no free space"):
        load_image_map(black, 0.05)
    with pytest.raises(MapError, match="needs its resolution"):
        load_map(black)


def test_resample_conservative():
    data = np.zeros((4, 4), np.int8)
    data[0, 0] = 100
    data[3, 3] = -1
    r = resample(GridMap(data, 0.05), 0.1)
    assert r.data.tolist() == [[100, 0], [0, -1]]
    up = resample(GridMap(np.array([[0, 100]], np.int8), 0.2), 0.1)
    assert up.data.tolist() == [[0, 0, 100, 100], [0, 0, 100, 100]]


def test_resample_refuses_a_result_beyond_the_cell_limit():
    import numpy as np
    import pytest

    from npfield_ros1.maps import GridMap, MapError, resample

    huge = GridMap(np.zeros((120, 120), np.int8), 50.0, name="office.yaml")  # a map_server file with resolution 50
    with pytest.raises(MapError, match=r"office.yaml: .*over the limit"):
        resample(huge, 0.1)
    assert resample(GridMap(np.zeros((120, 120), np.int8), 0.05), 0.1).shape == (60, 60)
    # A caller's own, smaller limit (a node's), also at the same resolution.
    with pytest.raises(MapError, match=r"m: .*60 x 60 cells, over the limit of 1000"):
        resample(GridMap(np.zeros((120, 120), np.int8), 0.05, name="m"), 0.1, max_cells=1000)
    with pytest.raises(MapError, match="over the limit of 1000"):
        resample(GridMap(np.zeros((40, 40), np.int8), 0.1), 0.1, max_cells=1000)
