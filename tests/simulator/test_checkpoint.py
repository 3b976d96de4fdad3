"""The simulator's checkpoint (simulator/checkpoint.py): a world saved and loaded goes on as
the world that was never stopped; a slot spoilt mid-write falls back to the frame before; a
checkpoint of another flight, or a file that is none, is refused with its name."""

import numpy as np
import pytest

from links.can.codec import LineCommandReceiver
from links.deflection import LineDeflection
from links.scenario import load
from simulator.checkpoint import CHECKPOINT_FILE, SLOT_BYTES, Checkpoint, CheckpointError, fingerprint
from simulator.world import World

LINES = LineDeflection(0.2, 0.05)


def fly(world: World, frames: int) -> None:
    for _ in range(frames):
        world.samples(world.truth())
        world.step(LINES)


def save(cp: Checkpoint, world: World) -> None:
    cp.save(world.k, {"world": world.dynamic_state(), "rx": LineCommandReceiver()})


def resumed(cp: Checkpoint) -> World:
    world = World(load("windy"))
    world.restore_state(cp.load()["world"])
    return world


def test_a_resumed_world_flies_on_as_the_one_never_stopped(tmp_path):
    original = World(load("windy"))
    fly(original, 30)
    cp = Checkpoint(tmp_path, fingerprint("windy"))
    save(cp, original)
    copy = resumed(Checkpoint(tmp_path, fingerprint("windy")))
    assert copy.k == 30
    fly(original, 50)
    fly(copy, 50)
    np.testing.assert_array_equal(copy.x, original.x)
    assert copy.samples(copy.truth()) == original.samples(original.truth())  # the same noise draws


def test_a_slot_spoilt_mid_write_falls_back_to_the_frame_before(tmp_path):
    world = World(load("windy"))
    cp = Checkpoint(tmp_path, "f")
    for _ in range(3):  # frames 0, 1, 2: slot 0 holds 2, slot 1 holds 1
        save(cp, world)
        world.step(LINES)
    path = tmp_path / CHECKPOINT_FILE
    blob = bytearray(path.read_bytes())
    blob[40] ^= 0xFF  # inside slot 0's pickle: the write of frame 2 cut short
    path.write_bytes(bytes(blob))
    assert Checkpoint(tmp_path, "f").load()["world"]["k"] == 1
    blob[SLOT_BYTES + 40] ^= 0xFF
    path.write_bytes(bytes(blob))
    with pytest.raises(CheckpointError, match=rf"{CHECKPOINT_FILE}: no whole checkpoint"):
        Checkpoint(tmp_path, "f").load()


def test_a_checkpoint_of_another_flight_is_refused_and_none_is_none(tmp_path):
    assert Checkpoint(tmp_path, "a").load() is None
    save(Checkpoint(tmp_path, "a"), World(load("windy")))
    with pytest.raises(CheckpointError, match="the checkpoint of another flight"):
        Checkpoint(tmp_path, "b").load()
    (tmp_path / CHECKPOINT_FILE).write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="no whole checkpoint"):
        Checkpoint(tmp_path, "a").load()


def test_the_checkpoint_pickle_keeps_generators_and_float_arrays_exactly():
    import pickle

    from simulator.checkpoint import dumps

    rng = np.random.default_rng(5)
    rng.integers(0, 2**32, dtype=np.uint32)  # a buffered half word: has_uint32 set
    values = np.array([-0.0, np.nan, np.inf, 5e-324, 1.0 / 3.0])
    shared = np.ones(3)
    back = pickle.loads(dumps({"rng": rng, "values": values, "pair": (shared, shared), "ints": np.arange(3)}))
    assert back["rng"].bit_generator.state == rng.bit_generator.state
    assert back["rng"].random(4).tolist() == rng.random(4).tolist()
    assert back["values"].tobytes() == values.tobytes() and back["values"].dtype == np.float64
    assert back["pair"][0] is back["pair"][1]  # one array stays one array
    assert back["ints"].dtype == np.arange(3).dtype
