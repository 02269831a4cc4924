"""Loader for BioP2E-format folders: DIR/<slug>/{original_protocol.txt, protocol_specific_notes.txt,
monitor_subtask_annotation.txt, action_function_annotation.json}. Works on any folder a user points
it at; a folder that is itself one protocol is accepted too."""

from protoact.biop2e.loader import (
    ANNOTATION_FILE,
    IR_FILE,
    NOTES_FILE,
    PROTOCOL_FILE,
    BioP2EProtocol,
    find_protocol_dirs,
    load_dataset,
    load_protocol_folder,
)

__all__ = ["ANNOTATION_FILE", "IR_FILE", "NOTES_FILE", "PROTOCOL_FILE", "BioP2EProtocol", "find_protocol_dirs",
           "load_dataset", "load_protocol_folder"]
