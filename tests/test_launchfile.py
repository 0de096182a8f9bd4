"""Launch-file parsing: every field, the stable PCG64 initialisation, and errors naming file, argument and field."""
from __future__ import annotations

import numpy as np
import pytest

from gcnsim.errors import BadInput
from gcnsim.launch import BufferArg, ImageArg, LocalArg, ScalarArg
from gcnsim.launchfile import load_launch, random_data
from gcnsim.paths import SHADERS_DIR

HEADER = 'kernel = "k"\nglobal = [128, 2]\nlocal = [64, 1]\n'


def write(tmp_path, body: str):
    path = tmp_path / "l.toml"
    path.write_text(HEADER + body)
    return path


def test_every_argument_kind(tmp_path):
    np.save(tmp_path / "d.npy", np.arange(4, dtype=np.int16))
    launch = load_launch(write(tmp_path, """
[[args]]
name = "a"
type = "buffer"
dtype = "float32"
count = 8
init = "ramp"
placement = "esram"
[[args]]
type = "buffer"
dtype = "int16"
count = 4
init = "file"
path = "d.npy"
[[args]]
name = "k"
type = "scalar"
dtype = "float4"
value = [1, 0, 0.5, 2]
[[args]]
name = "n"
type = "scalar"
dtype = "uint32"
value = 7
[[args]]
name = "tmp"
type = "local"
bytes = 512
[[args]]
name = "img"
type = "image"
format = "rgba8"
width = 4
height = 2
init = "ones"
"""))
    assert launch.global_size == (128, 2) and launch.local_size == (64, 1) and launch.num_groups == (2, 2)
    a, d, k, n, tmp, img = launch.args
    assert isinstance(a, BufferArg) and a.placement == "esram" and a.data.tolist() == list(range(8))
    assert d.name == "arg1" and d.data.dtype == np.int16 and d.data.tolist() == [0, 1, 2, 3]
    assert isinstance(k, ScalarArg) and k.value.dtype == np.float32 and k.value.tolist() == [1, 0, 0.5, 2]
    assert n.value.shape == () and n.value.dtype == np.uint32
    assert isinstance(tmp, LocalArg) and tmp.bytes == 512
    assert isinstance(img, ImageArg) and img.data.shape == (1, 2, 4, 4) and img.data.dtype == np.uint8


def test_random_is_pcg64_raw_words():
    words = np.random.PCG64(9).random_raw(3)
    floats = random_data(9, np.dtype(np.float32), 3)
    assert floats.tolist() == [float(np.float32((int(w) >> 40) * 2.0 ** -24)) for w in words]
    ints = random_data(9, np.dtype(np.int8), 3)
    assert ints.tolist() == [int(np.uint8(int(w) & 0xFF).view(np.int8)) for w in words]
    assert ((floats >= 0) & (floats < 1)).all()


@pytest.mark.parametrize("body,fragment", [
    ('[[args]]\nname = "x"\ntype = "buffer"\ndtype = "float33"\ncount = 4\n', "args[0] (x) field 'dtype'"),
    ('[[args]]\nname = "x"\ntype = "buffer"\ndtype = "float32"\ncount = 0\n', "args[0] (x) field 'count'"),
    ('[[args]]\nname = "x"\ntype = "buffer"\ndtype = "float32"\ncount = 4\ninit = "random"\n', "field 'seed'"),
    ('[[args]]\nname = "v"\ntype = "scalar"\ndtype = "float4"\nvalue = [1, 2]\n', "args[0] (v) field 'value'"),
    ('[[args]]\nname = "v"\ntype = "scalar"\ndtype = "uint8"\nvalue = 300\n', "out of range"),
    ('[[args]]\ntype = "texture"\n', "args[0] (arg0) field 'type'"),
    ('[[args]]\nname = "l"\ntype = "local"\n', "field 'bytes'"),
    ('[[args]]\nname = "f"\ntype = "buffer"\ndtype = "int8"\ncount = 4\ninit = "file"\npath = "no.npy"\n',
     "field 'path'"),
])
def test_errors_name_file_argument_and_field(tmp_path, body, fragment):
    path = write(tmp_path, body)
    with pytest.raises(BadInput) as err:
        load_launch(path)
    assert str(path) in str(err.value) and fragment in str(err.value)


def test_grid_errors(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text('kernel = "k"\nglobal = [100]\nlocal = [64]\n')
    with pytest.raises(BadInput, match="field 'global'.*multiple"):
        load_launch(path)
    path.write_text('global = [64]\nlocal = [64]\n')
    with pytest.raises(BadInput, match="field 'kernel'"):
        load_launch(path)
    with pytest.raises(BadInput, match="no such launch file"):
        load_launch(tmp_path / "missing.toml")


def test_shipped_launch_files_parse():
    import tomllib
    files = sorted((SHADERS_DIR / "launches").glob("*.toml"))
    assert len(files) >= 30
    for file in files:
        launch = load_launch(file)
        source = tomllib.loads(file.read_text()).get("source", f"launches/{file.stem}.cl")
        assert (SHADERS_DIR / source).is_file() and launch.args and launch.kernel


def test_sixteen_wide_vectors_are_written_with_x(tmp_path):
    launch = load_launch(write(tmp_path, '[[args]]\nname = "v"\ntype = "scalar"\ndtype = "float32x16"\nvalue = [' +
                               ", ".join(str(i) for i in range(16)) + ']\n[[args]]\nname = "h"\ntype = "scalar"\n'
                               'dtype = "float16"\nvalue = 1.5\n'))
    v, h = launch.args
    assert v.value.dtype == np.float32 and v.value.shape == (16,)
    assert h.value.dtype == np.float16 and h.value.shape == ()


def test_launch_defines(tmp_path):
    from gcnsim.launchfile import launch_defines
    path = tmp_path / "d.toml"
    path.write_text(HEADER + 'defines = { READS = 4, FAST = true }\n')
    assert launch_defines(path) == {"READS": 4, "FAST": None}
    path.write_text(HEADER + 'defines = { READS = [1] }\n')
    with pytest.raises(BadInput, match="field 'defines'"):
        launch_defines(path)
