"""The intermediate representation (Monitor Condition / Subtask blocks)."""

from protoact.ir.model import IntermediateParse, IRBlock, IRSubtask
from protoact.ir.text import parse_ir, write_ir

__all__ = ["IRBlock", "IRSubtask", "IntermediateParse", "parse_ir", "write_ir"]
