import pytest
from protoact.biop2e import ANNOTATION_FILE, find_protocol_dirs, load_dataset, load_protocol_folder
from protoact.errors import InputFileError


def test_loads_the_dev_split(data_root):
    protocols = load_dataset(data_root / "biop2e" / "dev", require=(ANNOTATION_FILE,))
    assert len(protocols) == 13
    osteo = next(p for p in protocols if p.slug == "osteoclasts")
    assert osteo.protocol_text.startswith("Initial state")
    assert osteo.annotation_ir.subtask_count == 44
    assert osteo.program["stages"]


def test_a_single_protocol_folder_is_accepted(data_root):
    folder = data_root / "biop2e" / "dev" / "osteoclasts"
    assert find_protocol_dirs(folder) == [folder]


def test_any_user_folder_works(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "original_protocol.txt").write_text("Centrifuge at 300 g for 5 min.", encoding="utf-8")
    (tmp_path / "not-a-protocol").mkdir()
    [p] = load_dataset(tmp_path)
    assert p.slug == "mine" and p.program is None and p.notes_text is None


@pytest.mark.parametrize("content", [b"", b"\xff\xfe\x00bad", b"   \n"])
def test_unusable_files_give_one_line_errors_naming_the_file(tmp_path, content):
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "original_protocol.txt").write_bytes(content)
    p = load_protocol_folder(tmp_path / "p")
    with pytest.raises(InputFileError) as info:
        _ = p.protocol_text
    assert "original_protocol.txt" in str(info.value) and "\n" not in str(info.value)


def test_missing_or_empty_folders(tmp_path):
    with pytest.raises(InputFileError, match="folder not found"):
        load_dataset(tmp_path / "nope")
    with pytest.raises(InputFileError, match="no BioP2E protocol folders"):
        load_dataset(tmp_path)
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "original_protocol.txt").write_text("x", encoding="utf-8")
    with pytest.raises(InputFileError, match=r"missing action_function_annotation\.json"):
        load_dataset(tmp_path, require=(ANNOTATION_FILE,))
