"""One quantity reader for every number the parser, the note reader and the validator use.

    >>> [q.canonical() for q in find_quantities("spin at 14,000xg for 5 min at 4 °C")]
    ['14000g', '5min', '4℃']
"""

from protoact.quantities.lexicon import Kind
from protoact.quantities.numbers import format_number
from protoact.quantities.reader import Quantity, find, find_quantities, first
from protoact.quantities.values import malformed_reason

__all__ = ["Kind", "Quantity", "find", "find_quantities", "first", "format_number", "malformed_reason"]
