"""Word lists and noun-phrase finders shared by the parser and the mapper.

Only general laboratory vocabulary lives here (container head nouns, device names, liquid words);
nothing is specific to a BioP2E protocol.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache, wraps

from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.nlp.guarded import guarded
from protoact.quantities import Kind, find_quantities

# Head nouns of containers (things a pipette dispenses into / a robot moves).
CONTAINER_HEADS = ("dish", "dishes", "flask", "flasks", "tube", "tubes", "plate", "plates", "beaker", "beakers",
                   "vial", "vials", "bottle", "bottles", "cryovial", "cryovials", "cryotube", "cryotubes", "bag", "jar", "cup", "well plate",
                   "chamber slide", "coverslip", "cassette", "reservoir", "trough", "column", "columns", "spin column",
                   "cuvette", "cuvettes", "microplate", "microplates", "microscope slide", "glass slide",
                   "culture vessel", "culture vessels")
# Devices with their own primitives.
CENTRIFUGE = "centrifuge"
INCUBATOR = "incubator"
# General-purpose devices (put_into_device / set_device / start_device / take_out_device).
DEVICE_HEADS = ("shaking water bath", "water bath", "shaker", "orbital shaker", "thermostatic shaker", "oven",
                "heating block", "thermomixer", "rotator", "mixer", "vortex mixer", "dry bath", "metal bath",
                "hybridization oven", "refrigerator", "fridge", "freezer", "ultrasonic cleaner", "sonicator",
                "cell-thawing device", "thawing device", "thawing instrument", "programmed freezer", "heat block",
                "heat-block", "thermoblock", "block heater", "thermal cycler", "thermocycler", "hot plate", "heating plate",
                "shaking incubator", "incubator shaker", "rocker", "nutator", "bath", "speed-vac", "speedvac", "vacuum concentrator")
# a sentence that refers back to an earlier setting ("spin again", "centrifuge as in step 2", "the same volume")
REFERS_BACK = re.compile(r"\b(?:again|repeat\w*|(?:the\s+)?same\s+(?:volume|amount|settings?|conditions?|speed|time)|"
                         r"as (?:before|above|previously|described|in step)|once more)\b", re.I)
FILTER_HEADS = ("strainer", "screen", "mesh", "filter", "sieve", "gauze")
LIQUID_WORDS = ("medium", "media", "solution", "buffer", "pbs", "saline", "serum", "fbs", "trypsin", "tryp", "edta",
                "collagenase", "dispase", "hyaluronidase", "dnase", "enzyme", "reagent", "water", "ethanol",
                "dmso", "hbss", "gbss", "d-hanks", "hanks", "dmem", "rpmi", "f12", "mem", "bsa", "cck-8", "cck8",
                "mtt", "liquid", "supernatant", "suspension", "filtrate", "mixture", "stain", "dye", "blue",
                "antibiotic", "penicillin", "streptomycin", "digest", "diluent", "lysis", "fixative",
                "paraformaldehyde", "formaldehyde", "glycerol", "ficoll", "percoll", "agarose", "gelatin",
                "matrigel", "accutase", "substance", "drug", "compound", "inhibitor")
WASTE_WORDS = ("waste", "discard", "bin")
TISSUE_WORDS = ("tissue", "pieces", "fragments", "fragment", "organ", "aorta", "pancreas", "liver", "lung", "bone",
                "cartilage", "biopsy", "explant", "explants", "particles", "chunks", "specimen", "sample",
                "artery", "vessel", "skin", "kidney", "heart", "brain", "muscle", "fat", "adipose", "pellet")
# one pattern per word list: a search for any of the words (the words are plain letters)
TISSUE_RE = re.compile(r"\b(?:" + "|".join(TISSUE_WORDS) + r")\b")
LIQUID_RE = re.compile(r"\b(?:" + "|".join(re.escape(w) for w in LIQUID_WORDS) + r")\b")
# patterns built from words at run time (a device's name, a name's head noun): compiled once each,
# since they outnumber re's own cache of compiled patterns and were recompiled on every call
compiled = lru_cache(maxsize=8192)(lambda pattern, flags=0: guarded(re.compile(pattern, flags)))

_STOP = frozenset(["a", "an", "the", "this", "that", "these", "those", "its", "their", "it", "them", "his", "her", "our", "your", "my", "into", "to", "from", "of", "in", "on", "onto", "at", "by", "for", "as", "with", "without", "containing", "contain", "contains", "and", "or", "but", "then", "is", "are", "was", "were", "be", "been", "being", "has", "have", "had", "each", "all", "every", "any", "some", "both", "either", "until", "till", "after", "before", "while", "when", "where", "which", "who", "whom", "whose", "than", "so", "such", "also", "transfer", "transferred", "place", "placed", "move", "moved", "remove", "removed", "put", "seed", "seeded", "add", "added", "dispense", "dispensed", "aspirate", "aspirated", "shake", "swirl", "observe", "install", "installed", "use", "using", "used", "take", "taken", "return", "returned", "set", "start", "collect", "collected", "resuspend", "resuspended", "wash", "washed", "rinse", "rinsed", "fill", "filled", "pour", "poured", "mix", "mixed", "keep", "culture", "cultured", "incubate", "incubated", "inside", "under", "over", "above", "below", "back", "steadily", "securely", "gently", "slowly", "same", "original", "existing", "current", "remaining", "empty", "clean"])
_KEEP_BEFORE_HEAD = frozenset({"culture", "empty", "new", "clean"})

_WORD = re.compile(r"[\w²³µμ%/.+-]+")


def _words_before(text: str, end: int, limit: int = 5) -> list[tuple[int, str]]:
    """(start, word) pairs for up to `limit` words ending at `end`, nearest last."""
    out = [(m.start(), m.group(0)) for m in _WORD.finditer(text, max(0, end - 80), end)]
    return out[-limit:]


def _phrase_ending(text: str, head_start: int, head_end: int) -> tuple[int, str]:
    start = head_start
    words = _words_before(text, head_start)
    for ws, word in reversed(words):
        w = word.lower().rstrip(".")
        if w in _STOP and w not in _KEEP_BEFORE_HEAD:
            break
        if w in _STOP:  # "culture", "new", "empty" modify a container ("new culture dish")
            start = ws
            continue
        if text[ws + len(word): start].strip(" ") not in ("",):
            break
        if not text[:ws].strip() and w in _opening_verbs():
            break  # "Swirl flask gently": the verb that opens the clause is no part of the name
        start = ws
    phrase = text[start:head_end].strip(" ,.;:")
    return start, phrase


@lru_cache(maxsize=1)
def _opening_verbs() -> frozenset[str]:
    from protoact.nlp.verbs import coordinated_verbs, run_on_verbs

    return coordinated_verbs() | run_on_verbs()


def _memo_list(fn: Callable[[str], list[tuple[int, str]]]) -> Callable[[str], list[tuple[int, str]]]:
    """Memoise a pure reading of one text (the rules read the same clause many times); each caller
    gets its own list."""
    cached = lru_cache(maxsize=8192)(lambda text: tuple(fn(text)))

    @wraps(fn)
    def wrapper(text: str) -> list[tuple[int, str]]:
        return list(cached(text))

    return wrapper


def _heads_pattern(heads: tuple[str, ...]) -> re.Pattern[str]:
    alts = "|".join(sorted((re.escape(h) for h in heads), key=len, reverse=True))
    return re.compile(rf"\b(?:{alts})\b", re.I)


_CONTAINER_RE = _heads_pattern(CONTAINER_HEADS)
_DEVICE_RE = _heads_pattern(DEVICE_HEADS + (CENTRIFUGE, INCUBATOR))
_FILTER_RE = _heads_pattern(FILTER_HEADS)


@_memo_list
def containers(text: str) -> list[tuple[int, str]]:
    """Container noun phrases in order, with their start offsets ("the 25 mL screw-cap tube" ->
    "25 mL screw-cap tube"). Device words ("centrifuge" in "centrifuge tube") stay part of it."""
    out = []
    for m in _CONTAINER_RE.finditer(text):
        start, phrase = _phrase_ending(text, m.start(), m.end())
        if phrase.lower() in ("tube", "tubes") and start > 0 and text[max(0, start - 12):start].lower().strip().endswith("pipette"):
            continue
        out.append((start, _clean_phrase(phrase)))
    return out


def first_container(text: str) -> str | None:
    found = containers(text)
    return found[0][1] if found else None


_BETWEEN = re.compile(r"^\s*(?:(?:the|a|an|each|every|another|its|their|all|well|wells|of|one|two|new)\s+)*$", re.I)


def container_after(text: str, words: tuple[str, ...]) -> str | None:
    """The container directly governed by one of `words` ("into the new culture dish" -> "new
    culture dish"); only determiners may stand between the word and the noun phrase."""
    return _container_after(text, tuple(words))


@lru_cache(maxsize=8192)
def _container_after(text: str, words: tuple[str, ...]) -> str | None:
    pattern = compiled(r"\b(?:" + "|".join(re.escape(w) for w in words) + r")\b", re.I)
    found = containers(text)
    for m in pattern.finditer(text):
        for start, phrase in found:
            if start >= m.end() and _BETWEEN.match(text[m.end():start]):
                return phrase
    return None


@_memo_list
def devices(text: str) -> list[tuple[int, str]]:
    out = []
    for m in _DEVICE_RE.finditer(text):
        word = m.group(0).lower()
        if word == CENTRIFUGE and re.match(r"\s*tubes?\b", text[m.end():]):
            continue  # "centrifuge tube" is a container
        before = re.search(r"([\w-]+)\s+$", text[max(0, m.start() - 40):m.start()])
        if before and re.match(r"^(?:[\w]+-(?:controlled|regulated|temperature)|thermostatic|orbital|rotary|heated|constant-temperature|shaking)$", before.group(1), re.I):
            word = f"{before.group(1).lower()} {word}"
        out.append((m.start(), word))
    return out


def first_device(text: str) -> str | None:
    found = devices(text)
    return found[0][1] if found else None


@lru_cache(maxsize=8192)
def filter_tool(text: str) -> str | None:
    """ "the 40 μm nylon strainer" -> "40μm nylon strainer"."""
    m = _FILTER_RE.search(text)
    if not m:
        return None
    _, phrase = _phrase_ending(text, m.start(), m.end())
    phrase = re.sub(r"(\d+)\s+(μm|µm|um)\b", r"\1\2", phrase)
    return _clean_phrase(phrase)


_LEADING = re.compile(r"^(?:(?:the|a|an|all|some|of|fresh|same|remaining|existing|original|pre-?warmed|an appropriate volume of|appropriate)\s+)+", re.I)


def _clean_phrase(phrase: str) -> str:
    phrase = _LEADING.sub("", phrase.strip())
    return phrase.strip(" ,.;:")


def clean_name(phrase: str) -> str:
    """Strip articles and filler from a noun phrase."""
    return _clean_phrase(phrase)


_MODIFIER_ONLY = re.compile(r"^\s*(?:[\w-]+ed|cold|ice-cold|hot|warm|fresh|sterile)\s*$", re.I)
_LIQUID_END = re.compile(
    r"\s+(?:and|to|into|in|onto|from|using|with a|with the|by|for|so|until|dropwise|slowly|then|before|after|per|each|"
    r"which|that|at|up\s+to|on(?=\s+(?:a|an|the|each|every|top|ice)\b))\b|[,;:()]|\.(?!\d)|$", re.I)  # "0.125% collagenase": a decimal point is no end


_VERBS = frozenset(["add", "centrifuge", "discard", "remove", "resuspend", "transfer", "wash", "rinse", "incubate", "culture", "seed", "filter", "aspirate", "collect", "place", "shake", "swirl", "digest", "count", "dilute", "observe", "measure", "return", "replace", "mix", "pipette", "stand", "leave", "allow", "let", "incubated", "then", "gently", "slowly", "carefully", "immediately"])


def liquid_after(text: str, start: int) -> str | None:
    """The liquid named from `start` up to the next clause break ("DMEM supplemented with 10% FBS")."""
    rest = text[start:]
    # allow "containing"/"supplemented with" inside a liquid's name
    m = _LIQUID_END.search(rest)
    if m and rest[m.start():m.start() + 1] == "(" and _MODIFIER_ONLY.match(rest[:m.start()]) and (close := rest.find(")", m.start())) != -1 \
            and close - m.start() <= 30:
        # "pre-warmed (65 °C) CTAB buffer": the aside qualifies the word before it; the name goes on after it
        rest = rest[:m.start()].rstrip() + " " + rest[close + 1:].lstrip()
        m = _LIQUID_END.search(rest)
    name = rest[: m.start()] if m else rest
    # rule paired_ingredients: "PBS without calcium and magnesium", "medium with penicillin and
    # streptomycin" -- a name ending in "with(out) X" continues over "and Y" (Y no verb)
    while m and re.search(r"\b(?:with|without|free of)\s+[\w%.-]+$", name) and (
            pm := re.match(r"\s+and\s+([a-z][\w-]*)\b", rest[m.start():])) and pm.group(1).lower() not in _VERBS:
        end = m.start() + pm.end()
        m2 = _LIQUID_END.search(rest, end)
        name = rest[: m2.start()] if m2 else rest
        m = m2
    # "70% ethanol stored at -20 °C", "TE warmed to 37 °C": a participle before its own setting describes
    # the liquid; it is no part of the name
    if m and m.group().strip().lower() in ("at", "to", "in", "on", "for") and (pm := _TRAILING_PARTICIPLE.search(name)) \
            and pm.start() > 0:
        name = name[:pm.start()]
    # "F12 culture medium containing 20% FBS and add it" -> keep up to "and"
    name = _clean_phrase(_without_trailing_setting(name))
    # "100-200 µL aliquots of peroxide", "an aliquot of lysis buffer": a portion of the liquid is that liquid;
    # "2 ml trypsin on" (bench notes): the particle of the verb left out is no part of the name
    name = _TRAILING_PARTICLE.sub("", _PORTION_OF.sub("", re.sub(r"^(?:each|every)\s+(?=\S)", "", name, flags=re.I)))
    # "1-5 µL containing 10 ng of plasmid DNA": what the volume contains is the liquid drawn
    name = _CONTAINING.sub("", name)
    return name or None


_TRAILING_PARTICIPLE = re.compile(r"(?<=\S)\s+(?:(?!(?:red|seed|bed|need)$)[a-z]{3,}ed|kept|held|frozen|made)$")
_CONTAINING = re.compile(r"^containing\s+(?:(?:~\s*)?[\d.,]+\s*(?:[A-Za-zµμ]{1,3}\s*)?(?:[-–]\s*[\d.,]+\s*)?[A-Za-zµμ]{1,3}\s+of\s+)?(?=\S)", re.I)


_TRAILING_PARTICLE = re.compile(r"\s+(?:on|off|in|out|over|directly|immediately|carefully|gently|slowly|quickly)$", re.I)
_PORTION_OF = re.compile(r"^(?:(?:~\s*)?\d+(?:[.,]\d+)?(?:\s*[-–]\s*\d+(?:[.,]\d+)?)?\s*(?:mL|ml|μL|µL|uL|μl|ul|µl)\s+)?"
                         r"(?:aliquots?|portions?)\s+of\s+(?=\S)", re.I)


_SETTING_KINDS = frozenset({Kind.DURATION, Kind.TEMPERATURE, Kind.SPEED, Kind.FORCE})
_SETTING_LEAD = re.compile(r"\s+(?:over|at|for|in|on|during|within|every|each|@)\s*$", re.I)


def _without_trailing_setting(name: str) -> str:
    """"70% ethanol overnight", "TBST over 1 h": a duration or temperature that ends the phrase is the
    operation's setting, not part of the liquid's name (one before a noun, "70 °C buffer", is)."""
    for found in find_quantities(name):
        if found.kind in _SETTING_KINDS and found.span[0] > 0 and not name[found.span[1]:].strip(" .,;)"):
            head = _SETTING_LEAD.sub("", name[:found.span[0]].rstrip())
            return head if head.strip() else name
    return name


@lru_cache(maxsize=8192)
def is_liquid_word(text: str) -> bool:
    low = text.lower()
    return LIQUID_RE.search(low) is not None
