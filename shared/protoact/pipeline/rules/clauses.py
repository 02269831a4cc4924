"""Reading a protocol into a clause structure: initial state, numbered steps, sentences, clauses.

Linear in the length of the text: every pass is a regular-expression scan or a split.
"""

from __future__ import annotations

import unicodedata
from dataclasses import dataclass, field, replace
from functools import cached_property

from protoact.nlp import fastre as re  # re, with its module-level calls cached and guarded (same answers)
from protoact.nlp.guarded import guarded
from protoact.nlp.verbs import alternation, coordinated_verbs, run_on_verbs
from protoact.pipeline.rules import quantities as q

_STEP_MARK = re.compile(
    r"^\s*(?:step\s*)?(?:\(\s*(\d{1,2}|[a-zA-Z])\s*\)|(\d{1,2}|[a-zA-Z])\s*[.)](?=\s)|(\d{1,2})\s*[:：]|"
    # a section number "3.1", "3.1.2." before a word that is no unit ("2.5 mL of PBS ..." is an amount)
    r"(\d{1,2}(?:\.\d{1,2}){1,3})\.?(?=\s+(?!(?:mL|ml|µl|μl|ul|uL|L|l|g|mg|µg|μg|ng|kg|h|hr|hrs|min|mins|sec|secs|s|x|M|mM|"
    r"µM|μM|nM|U|units?|volumes?|vol|%|°C|ºC|℃|cm|mm|nm|µm|μm|OD|x\s*g)\b)[A-Za-z(]))\s*", re.I)
_INITIAL = re.compile(r"^\s*(?:initial (?:state|condition)s?|starting (?:material|state)|materials?|prerequisites?)\s*[:：]\s*", re.I)
# (no sentence ends after a title or a short form that a name or a number follows: "Mr. Frosty", "Dr. Smith",
# "Fig. 2", "No. 5", "approx. 5 mL", "cat. no.", "vs.")
_SENTENCE_END = re.compile(r"(?<=[.;!?])(?<!\bMr\.)(?<!\bMrs\.)(?<!\bMs\.)(?<!\bDr\.)(?<!\bSt\.)(?<!\bNo\.)(?<!\bno\.)"
                           r"(?<!\bFig\.)(?<!\bfig\.)(?<!\bFigs\.)(?<!\bRef\.)(?<!\bvs\.)(?<!\bapprox\.)(?<!\bcat\.)(?<!\bCat\.)"
                           r"\s+(?=[A-Z(]|\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL)\s+(?:of\b|[a-z]))")
# Clause boundaries inside a sentence: ", and", ", then", "and then", "; ", ", followed by".
_CLAUSE_SPLIT = re.compile(
    r",?\s+and then\s+|,\s*then\s+|;\s+|,\s*followed by\s+|\s+then\s+|,\s+and\s+(?=[a-z]+\b)|,\s+(?=(?:add|centrifuge|discard|remove|"
    r"resuspend|transfer|wash|rinse|incubate|culture|seed|filter|aspirate|collect|place|shake|swirl|digest|count|"
    r"dilute|observe|measure|return|replace|cut|mince|allow|leave|let|stand|adjust|layer|stop|rock|pipette|triturate|vortex|"
    r"invert|spin|flick)\b(?!-))|\s+and\s+(?=(?:add|centrifuge|discard|adjust|"
    r"remove|resuspend|transfer|wash|rinse|incubate|culture|seed|filter|aspirate|collect|place|shake|gently|swirl|"
    r"digest|count|dilute|observe|measure|read|return|replace|calculate|continue|cut|mince|allow|leave|let\s+(?:(?:it|them)\s+)?(?:stand|sit|rest|settle|cool|dry|drain)|perform|layer|put\s+(?:the|it|them)\s+[^,;]*?\bback)\b)"
    # an irregular participle in passive prose ("... were shaken for 15 s and left for 3 min")
    r"|\s+and\s+(?=(?:left|kept|held|spun|shaken|frozen)\s+(?:for|at|on|in|overnight)\b)"
    # rule adverb_then_verb: "... and slowly layer the blood on top" is a new clause
    r"|\s+and\s+(?=(?:slowly|carefully|gently)\s+(?:layer|overlay|add|transfer|pipette|dispense|pour|collect)\b)"
    # "..., pipette up and down to break the clumps": mixing by pipetting is a clause of its own
    r"|(?:,|\s+and)\s+(?=(?:gently\s+)?pipett?e?\s+(?:\w+\s+)?up\s+and\s+down\b)"
    # rule learned_clause_verbs: the verbs that open a coordinated clause in the WLP training split
    # ("... and spin for 1 min", "..., vortex"), and the capitalised ones that open an instruction whose
    # full stop is missing ("... the trypsin Centrifuge at 500 rpm"); see protoact.nlp.verbs
    # (with their past participles, "... into a tube and centrifuged at 50 x g", in passive prose; "&" in
    # bench shorthand: "add 1 mL SOC & shake 1 h")
    r"|(?:\s+(?:and|&)|,)\s+(?=(?:" + alternation(coordinated_verbs()) + r")(?:e?d)?\b(?![-/]))"
    # compound drying and freezing verbs, too rare in the training split to be learned
    r"|(?:\s+and|,)\s+(?=(?:air|spin|blot|vacuum)[- ]?dr(?:y|ied)\b|(?:snap|flash)[- ]freez\w*|heat[- ]inactivat\w*)"
    r"|(?<=[a-z0-9)%])\s+(?=(?-i:(?:" + alternation(run_on_verbs(), capitalised=True) + r"))\b(?![-/]))",
    re.I)


# "-ed" words after a word that is neither a form of "be"/"have", nor a coordinator, nor the start
# of the clause (after adverbs): "the resuspended cells", "X-100 diluted in TBS", "washed cells"
_MODIFIER_PARTICIPLE = re.compile(
    r"((?<![\w-])(?!(?:is|are|was|were|be|been|being|has|have|had|and|then|or|gently|carefully|slowly|immediately|briefly|"
    r"quickly|thoroughly|well|again|first|next)\b)[\w%.-]+[ ,]+)([a-z]{3,}ed)\b(?!\s*$)")


_LIQUID_NAME_WORD = re.compile(r"((?<![\w-])(?!(?:and|then|or)\b)[\w%.µμ-]+\s+)([a-z]+)(?=\s+(?:buffers?|solutions?|reagents?|mix|stock)\b)")


@dataclass(frozen=True)
class Clause:
    """One instruction-sized piece of a step, with the quantities found in it."""

    step: str  # the step label ("1", "a", "" when unnumbered)
    text: str
    condition: str | None = None  # "when the cells become rounded" -> the condition text
    volume: str | None = None
    volumes: tuple[str, ...] = ()
    force: str | None = None
    speed: str | None = None
    duration: str | None = None
    temperature: str | None = None
    co2: str | None = None
    density: str | None = None
    wavelength: str | None = None
    mesh: str | None = None
    size: str | None = None
    times: int | None = None
    # "if the pellet is loose, spin again": the condition of a branch (not a state to wait for); an
    # action program has no branches, so such a clause is recorded, never run unconditionally
    branch: str | None = None
    # why the clause is recorded but not run (its sentence is `not_understood` with this reason)
    withheld: str | None = None
    # an operation named only as the time of another ("before centrifugation"): a later step states it,
    # so it is recorded as a part not read and never run
    refers_ahead: bool = False
    # Where in the protocol text (as given) the sentence this clause was read from lies: the clause
    # text itself is rewritten (normalised, passive -> imperative), its source span is not.
    source: tuple[tuple[int, int], ...] = ()

    @property
    def low(self) -> str:
        return self.text.lower()

    @cached_property
    def verb_low(self) -> str:
        """`low` with the participles that only describe a thing blanked out (same length, so spans
        hold): "add the buffer to the resuspended cells" and "triton diluted in TBS" resuspend and
        dilute nothing. A participle at the head of the clause or after a form of "be" is a verb."""
        low = _MODIFIER_PARTICIPLE.sub(lambda m: m.group(1) + "_" * len(m.group(2)), self.low)
        # "add 150 µL of rinse buffer", "resuspension buffer": a word naming a liquid washes nothing
        return _LIQUID_NAME_WORD.sub(lambda m: m.group(1) + "_" * len(m.group(2)), low)


@dataclass
class ProtocolText:
    initial_state: str | None
    steps: list[tuple[str, str]] = field(default_factory=list)  # (label, text)
    # parallel to `steps`: the spans (into the original text) of the lines each step was joined from
    step_lines: list[tuple[tuple[int, int], ...]] = field(default_factory=list)
    initial_span: tuple[int, int] | None = None


# Other spellings of a verb the recognisers know, read as that verb where a verb stands: the American
# "pipet" ("pipet 20 µl", "pipeting") is "pipette", and "suspend the pellet in 1 ml" is "resuspend" (the
# operation is the same: cells taken up in a liquid)
_VERB_SPELLING = re.compile(r"\b(?:([Pp])ipet(s|ed|ted|ing|ting)?|([Ss])uspend(s|ing)?)\b(?!-)")
# "pipette off the supernatant", "pipet off media from cells": a removal (the verb the removal rules read)
# (a layer or phase pipetted off is kept or discarded as the text goes on to say: left as written)
_PIPETTE_OFF = re.compile(r"\b([Pp])ipett?e?\s+off\b(?![^.;,]*\b(?:layers?|phases?|interphase)\b)")
# "remove and discard the medium", "aspirate off and discard": one removal to waste, not two removals
REMOVE_AND_DISCARD = re.compile(r"\b(?:remove|aspirate|withdraw|decant|siphon)(?:\s+off)?\s+and\s+"
                                 r"(?P<next>(?:d(?=iscard|ispose)|t(?=hrow\s+away))\w*)\b", re.I)


def _discard_only(m: re.Match[str]) -> str:
    verb = m.group("next")
    return verb[0].upper() + verb[1:] if m.group(0)[0].isupper() else verb  # "Remove and discard" -> "Discard"


_PIPETTE_FORM = {"": "ipette", "s": "ipettes", "ed": "ipetted", "ted": "ipetted", "ing": "ipetting", "ting": "ipetting"}


_VERB_PLACE = re.compile(r"(?:^|[\n.;:,)]\s*|\b(?:then|and|to|by|\w+ly)\s+|^\s*(?:[-*•–]|\d+[.)])\s*)$")


def _verb_spelling(m: re.Match[str]) -> str:
    # only the verb: a "pipet tip box" keeps the text's own words (a name is written as the text writes it)
    if not _VERB_PLACE.search(m.string[max(0, m.start() - 12):m.start()]):
        return m.group(0)
    if m.group(1):
        return m.group(1) + _PIPETTE_FORM[m.group(2) or ""]
    return ("R" if m.group(3) == "S" else "r") + "esuspend" + (m.group(4) or "")


def _tab_table_as_pipes(text: str) -> str:
    """A table pasted from a sheet (two or more consecutive lines whose cells are separated by tabs) written
    with pipes, as the table reader reads it; a lone tab elsewhere is a space."""
    if "\t" not in text:
        return text
    lines = text.split("\n")
    tabbed = [("\t" in ln.strip() and "|" not in ln) for ln in lines]
    out = []
    for k, ln in enumerate(lines):
        in_table = tabbed[k] and ((k > 0 and tabbed[k - 1]) or (k + 1 < len(lines) and tabbed[k + 1]))
        out.append(" | ".join(c.strip() for c in ln.strip().split("\t")) if in_table else ln)
    return "\n".join(out)


def normalise(text: str) -> str:
    text = unicodedata.normalize("NFC", text).replace("\r\n", "\n").replace("\r", "\n")
    text = _tab_table_as_pipes(text)
    text = text.replace("\u00a0", " ").replace("\t", " ").replace("\u00b5", "\u03bc")  # micro sign -> Greek mu
    text = text.replace("\\times", "×").replace("\\", "")
    text = re.sub(r"\((\d[\d.\s]*[×x*]\s*10\^?\d+)\)", r"\1", text)  # "(5 × 10^5) cells/mL"
    text = re.sub(r"(?<=\d),(?=\d{3}\b)", "", text)  # "1,000 rpm" -> "1000 rpm"
    text = re.sub(r"(?<=\d) +%", "%", text)  # "75 % ethanol" names the liquid as "75% ethanol" does
    # a footnote mark glued to a word's end ("750 µl* of buffer", "buffer RW1*,") is no part of a name or unit
    text = re.sub(r"(?<=[\w)\]%])[*†‡]+(?=[\s,.;:)]|$)", "", text)
    text = _VERB_SPELLING.sub(_verb_spelling, text)  # "pipet 20 µl", "suspend the cells in": known verbs
    text = _PIPETTE_OFF.sub(lambda m: m.group(0) if not _VERB_PLACE.search(m.string[max(0, m.start() - 12):m.start()])
                            else ("R" if m.group(1) == "P" else "r") + "emove", text)
    text = REMOVE_AND_DISCARD.sub(_discard_only, text)
    # rule number_word_duration: "for three days" is "for 3 days"
    text = _NUMBER_WORD_TIME.sub(lambda m: str(_NUMBER_WORDS[m.group(1).lower()]) + " ", text)
    text = expand_shorthand(text)
    text = bench_layout(text)
    text = re.sub(r"[ ]{2,}", " ", text)
    return text


# ----------------------------------------------------------------- round 7: bench-note wording
# rule arrow_is_then: "add the enzyme -> incubator, 37 °C / 5% CO2, 15 min" -- an arrow chains the next
# action; an arrow straight to a device names what happens there (incubator -> incubate, centrifuge ->
# centrifuge, water bath / ice -> place in it).
_ARROW = re.compile(r"\s*(?:->|→|⟶|=>)\s*(?P<dev>(?:the\s+)?(?:incubator|centrifuge|water bath|ice|fridge|refrigerator|freezer)\b)?,?\s*", re.I)
_ARROW_DEVICE = {"incubator": "incubate", "centrifuge": "centrifuge"}


def _arrow(m: re.Match[str]) -> str:
    dev = (m.group("dev") or "").lower().removeprefix("the ").strip()
    if not dev:
        return ", then "
    rest = m.string[m.end():]
    verb = _ARROW_DEVICE.get(dev)
    if verb:
        return f", then {verb} " + ("at " if re.match(r"\d", rest) else "")
    return f", then place it in the {dev}" + (", " if rest and not rest.startswith((".", ";")) else "")


# rule slash_settings: "37 °C / 5% CO2" is "37 °C, 5% CO2"
_SLASH_SETTINGS = re.compile(r"(°C|℃)\s*/\s*(?=\d+(?:\.\d+)?\s*%\s*CO)")
# rule next_day: "Next day:", "The next day,", "On the following day" -> "After 24 h, "
_NEXT_DAY = re.compile(r"\b(?:on\s+)?(?:the\s+)?(?:next|following)\s+day\s*[:,–-]?\s*(?=[A-Za-z])", re.I)
# rule times_suffix: "with PBS ×3", "wash x2" (a multiplication sign straight before a small count, not a
# density "× 10^6") -> "3 times"
_TIMES_SUFFIX = re.compile(r"(?<=[A-Za-z)])\s+[×x]\s?([2-6])(?![\d^.]|\s*10)\b")
# rule each_amount: "with PBS 3 times (2 mL each)" -> "with 2 mL of PBS 3 times"
_EACH_AMOUNT = re.compile(r"\bwith\s+(?P<liq>(?:[\w%.-]+\s+){0,3}?[\w%.-]+)\s+(?P<n>\d\s+times|twice|thrice)\s*"
                          r"\(\s*(?P<vol>\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL))\s+each\s*\)", re.I)
# rule action_gloss_dropped: "Rinse the tissue twice with PBS (swirl, then aspirate off)" -- a bracket that
# only spells the rinse/wash cycle in bare verbs is the cycle the wash rules write anyway
_GLOSS = re.compile(r"(?P<head>\b(?:rinse|wash)\w*\b[^()\n]*?)\s*\((?P<g>(?:swirl|rock|tilt|shake|mix|aspirate|remove|discard|"
                    r"pour|decant)[^()]*)\)", re.I)
# rule plating_is_seeding: the verb "plate" ("Plate 10 mL per dish", "plated the cells into") is seeding;
# "K dishes" in brackets after "per <vessel>" is how many vessels get that amount
_PLATE_VERB = re.compile(r"(?:(?<=^)|(?<=[\n.;:]\s)|(?<=, then\s)|(?<=\band\s)|(?<=\bthen\s)|(?<=\)\s))(?P<p>[Pp])lat(?P<e>e|ed|ing)\b(?=\s+(?:\d|the\b|them\b|out\b|cells?\b|it\b|into\b|onto\b|at\b))", re.M)
_PER_VESSELS = re.compile(r"\bper\s+(?P<v>(?:[\w.-]+\s+){0,3}?(?:dish|flask|plate|well|tube))\s*\(\s*(?P<k>\d+|two|three|four|five|six)\s+\w+\s*\)", re.I)
# rule back_into_device: a verbless "Back into the incubator." puts the current vessel back
_BACK_INTO = re.compile(r"(?:(?<=^)|(?<=[\n.;]\s)|(?<=\)\s))(?:and\s+)?back\s+(?:in|into|to)\s+the\s+(?P<d>incubator|fridge|refrigerator|water bath)\b", re.I | re.M)


# rule dropwise_addition: "put 9 mL of medium into a 15 mL tube and add the thawed cells to it drop by drop"
# -- the cells are all of what the current vessel holds, moved into the tube just named (a transfer)
_DROPWISE = re.compile(r"(?P<pre>\binto\s+(?:a|an|the)\s+(?P<c>[^,.;]*?\b(?:tube|flask|dish|vial|bottle|plate))\b)(?P<mid>[^.;]*?)"
                       r"\badd\s+(?:the\s+)?(?:thawed\s+|resuspended\s+|washed\s+)?(?:cells|cell suspension|suspension)\s+(?:to|into)\s+it\s+"
                       r"(?P<how>drop\s*by\s*drop|dropwise|slowly)", re.I)
# rule bracket_alias: "complete medium (MEM supplemented with 10% FBS)" defines the short name; every use of
# the short name is the bracketed liquid (a short bracket naming a base liquid with a supplement)
_ALIAS = re.compile(r"\b(?P<alias>(?:[A-Za-z][\w-]*\s+)?(?:medium|media|buffer))\s*\((?P<name>[A-Z][\w-]*(?:\s+[\w%.-]+){0,2}\s+"
                    r"(?:supplemented with|with|containing|\+)\s+[\w%.\s-]{1,30}?)\)")


def bracket_alias(text: str) -> str:
    for m in list(_ALIAS.finditer(text))[:3]:
        alias, name = m.group("alias"), m.group("name").strip()
        if "," in name or len(name.split()) > 7 or alias.lower().split()[0] in ("the", "a", "an", "of", "and", "in", "with"):
            continue
        text = text.replace(m.group(0), name, 1)
        text = re.sub(r"\b" + re.escape(alias) + r"\b", name, text, flags=re.I)
    return text


_WORD_OF = {"2": "two", "3": "three", "4": "four", "5": "five", "6": "six"}


def bench_layout(text: str) -> str:
    text = _SLASH_SETTINGS.sub(r"\1, ", text)
    text = _ARROW.sub(_arrow, text)
    text = _NEXT_DAY.sub("After 24 h, ", text)
    text = _TIMES_SUFFIX.sub(lambda m: f" {m.group(1)} times", text)
    text = _EACH_AMOUNT.sub(lambda m: f"with {m.group('vol')} of {m.group('liq')} {m.group('n')}", text)
    text = _GLOSS.sub(lambda m: m.group("head"), text)
    text = _PLATE_VERB.sub(lambda m: ("S" if m.group("p") == "P" else "s") + {"e": "eed", "ed": "eeded", "ing": "eeding"}[m.group("e")], text)
    text = _PER_VESSELS.sub(lambda m: f"into each of {_WORD_OF.get(m.group('k'), m.group('k'))} {m.group('v')}"
                            + ("es" if m.group("v").endswith("dish") else "s"), text)
    text = _DROPWISE.sub(lambda m: f"{m.group('pre')}{m.group('mid')}transfer all the cell suspension into the {m.group('c')} {m.group('how')}", text)
    text = bracket_alias(text)
    text = _BACK_INTO.sub(lambda m: f"Return it to the {m.group('d')}", text)
    return text


# ----------------------------------------------------------------- round 6: terse lab shorthand
# rule terse_shorthand: bench notes write "RT", "o/n", "sup.", "susp.", "w/", "w/o", "calc.", "A450",
# "100 μL/well", "DMEM + 10% FBS", "5 mL DMEM" (no "of") and "Five millilitres"; each is rewritten to
# the long form the other rules read. Only unambiguous forms are touched (word-bounded, case-sensitive
# where the short form is also a word).
# a run or a device the line names before a list of settings ("spin at 10K, 17 °C, 20 minutes")
_RUN_BEFORE = re.compile(r"\b(?:spin|spun|centrifug|microfug|shak|rotat|rock|vortex|mix|incubat|heat|warm|cool|chill|thaw|run|cycl|"
                         r"stor|keep|hold|place|put|set|bath|block|oven|incubator|thermo|rotor)", re.I)
_SHORTHAND = (
    (re.compile(r"\bRT\b"), "room temperature"),
    (re.compile(r"\bo/n\b", re.I), "overnight"),
    (re.compile(r"\bw/o(?=\s)"), "without"),
    (re.compile(r"\bw/(?=\s)"), "with"),
    (re.compile(r"\b(?:approx\.|~)\s*(?=\d)"), "about "),
    # bench shorthand: "aspirate sup", "discard the supe", "pipet off supers", "resusp in 1 ml"
    (re.compile(r"\b((?:aspirat|discard|remov|decant|collect|transfer|pour|pipett?e?)\w*(?:\s+off)?(?:\s+(?:the|all(?:\s+the)?))?\s+)"
                r"sup(?:e|t|n|ers?|es)?\b(?!\.)", re.I), r"\1supernatant"),
    (re.compile(r"\b([Rr])esusp?\b\.?"), r"\1esuspend"),
    # "asp media", "PBS wash 5 ml, asp": a bench note's aspirate (lower case: "Asp" is aspartate), opening a
    # step or a clause
    (re.compile(r"(?m)(^\s*(?:[-*•–]\s+|\d{1,2}[.)]\s+)?|[,;]\s+|\bthen\s+)asp\b(?!\.)"), r"\1aspirate"),
    # "37C 3-5 min", "room temperature, 10 min" as a clause of its own: a bench note's hold at that temperature
    # (not the settings listed after a run: "spin at 10K, 17 °C, 20 minutes")
    (re.compile(r"(?m)(^\s*(?:[-*•–]\s+|\d{1,2}[.)]\s+)?|[,;]\s+)(-?\d+(?:\.\d+)?\s*(?:°\s*C|℃|C)|room temperature)\s*,?\s+"
                r"(?=\d+(?:\.\d+)?(?:\s*[-–]\s*\d+(?:\.\d+)?)?\s*(?:min|mins|minutes|h|hr|hrs|hours|sec|secs|seconds|')(?=\s*(?:[,;.]|$)))"),
     lambda m: m.group(0) if _RUN_BEFORE.search(m.string[m.string.rfind("\n", 0, m.start()) + 1:m.start()])
     else f"{m.group(1)}incubate at {m.group(2)} for "),
    # "+ 250 µl buffer, invert" in bench notes: a plus opening a step or clause adds what follows
    (re.compile(r"(?:(?<=^)|(?<=[.;,:)]\s)|(?<=\n))\s*\+\s*(?=\d)"), "add "),
    (re.compile(r"(?m)^(\s*[-*•–]\s+)\+\s*(?=\d)"), r"\1add "),  # "- + 250 µl SOC" in a bullet list
    # "ice 30 min", "back on ice 2 min": a bench note's hold on ice (its verb left out)
    (re.compile(r"(?im)^(\s*(?:[-*•–]\s+|\d{1,2}[.)]\s+)?)(?:back\s+)?(?:on\s+)?ice(?:,)?\s+(?:for\s+)?(?=\d+(?:\.\d+)?\s*(?:min|mins|minutes|h|hr|hrs|hours|s|sec|secs|seconds)\b)"),
     r"\1place on ice for "),
    (re.compile(r"\btip\s+off\b", re.I), "pour off"),
    # "add a 78-µL drop of water", "a 0.5-mL aliquot of the lysate": that amount of the liquid
    (re.compile(r"\ban?\s+(\d+(?:\.\d+)?)\s*-\s*(µL|μL|µl|μl|ul|uL|mL|ml)\s+(?:drop|droplet|aliquot|portion|volume)\s+of\s+"),
     r"\1 \2 of "),
    (re.compile(r"\bup\s*(?:&|/)\s*down\b", re.I), "up and down"),
)
_ABBREV_DOT = {"sup": "supernatant", "supt": "supernatant", "supn": "supernatant", "susp": "suspension",
               "calc": "calculate", "soln": "solution", "approx": "approximately", "conc": "concentration",
               "temp": "temperature", "vol": "volume", "centr": "centrifuge"}
_ABBREV_RE = re.compile(r"\b(" + "|".join(_ABBREV_DOT) + r")\.")
_ABSORBANCE = re.compile(r"\b(?P<verb>(?i:read|measure|record|determine|detect)\w*|at)\s+(?:the\s+)?A\s?(?P<a>\d{3})(?:\s?nm)?\b"
                         r"|\bOD\s?(?P<od>\d{3})(?:\s?nm)?\b|\bA(?P<nm>\d{3})\s?nm\b")
_PER_WELL = re.compile(r"\s*/\s*well\b", re.I)
_PLUS_SUPPLEMENT = re.compile(r"(?<=[A-Za-z0-9)])\s*\+\s*(?=\d+(?:\.\d+)?\s*%\s*[A-Za-z])")
_NUMBER_WORD_VOLUME = re.compile(r"\b(one|two|three|four|five|six|seven|eight|nine|ten|twelve|fifteen|twenty|\d+(?:\.\d+)?)\s+"
                                 r"(millilit(?:re|er)s?|microlit(?:re|er)s?)\b", re.I)
_MORE_NUMBERS = {"fifteen": 15, "twenty": 20}
# "5 mL DMEM" / "10 μL CCK-8": a volume straight before a liquid name (capitalised or a liquid word)
# and not before a container ("15 mL centrifuge tube", "50 mL tube")
_VOLUME_NO_OF = re.compile(r"(\d+(?:\.\d+)?\s*(?:mL|ml|μL|µL|uL|μl|ul))\s+(?!of\b)(?=([A-Za-z][\w/.-]*|\d+(?:\.\d+)?%)((?:\s+[\w/%.-]+){0,3}))")
_CONTAINER_AFTER = re.compile(r"\b(?:tubes?|flasks?|dish(?:es)?|plates?|vials?|bottles?|beakers?|cryovials?|bags?|wells?|"
                              r"reservoirs?|syringes?|pipettes?|conical|centrifuge|falcon|eppendorf)\b", re.I)
_LIQUIDISH = re.compile(r"^(?:\d+(?:\.\d+)?%|[A-Z][\w/.-]*|medium|media|buffer|saline|serum|trypsin|tryp|water|ethanol|fresh|complete|culture|pbs|"
                        r"the|ice-cold|cold|warm|pre-?warmed)$")


_LIQUID_NOUN = re.compile(r"\b(?:drug|compound|substance|reagent|solution|dilutions?|stain|dye|inhibitor|antibod\w+|suspension|mixture|"
                          r"medium|media|buffer|serum|trypsin|collagenase|enzyme|water|ethanol|pbs)\b", re.I)


def _volume_of(m: re.Match[str]) -> str:
    word, after = m.group(2), m.group(3) or ""
    after = re.split(r"\b(?:per|each|into|to|in|on|onto|from|for|at|and|with)\b|[,;(]", after)[0]
    if _CONTAINER_AFTER.search(word + " " + after) or not (_LIQUIDISH.match(word) or _LIQUID_NOUN.search(word + " " + after)):
        return m.group(0)
    return m.group(1) + " of "


def _number_volume(m: re.Match[str]) -> str:
    n = m.group(1).lower()
    value = _NUMBER_WORDS.get(n, _MORE_NUMBERS.get(n)) if not n[0].isdigit() else m.group(1)
    unit = "mL" if m.group(2).lower().startswith("milli") else "μL"
    return f"{value} {unit}"


def expand_shorthand(text: str) -> str:
    for pattern, repl in _SHORTHAND:
        text = pattern.sub(repl, text)
    text = _ABBREV_RE.sub(lambda m: _ABBREV_DOT[m.group(1)] + ("." if re.match(r"\s+[A-Z0-9(]|\s*(?:\n|$)", m.string[m.end():]) else ""), text)
    text = _ABSORBANCE.sub(lambda m: (m.group("verb") + " " if m.group("verb") and m.group("verb") != "at" else "")
                           + f"the absorbance at {m.group('a') or m.group('od') or m.group('nm')} nm", text)
    text = _PER_WELL.sub(" per well", text)
    text = _PLUS_SUPPLEMENT.sub(" supplemented with ", text)
    text = _NUMBER_WORD_VOLUME.sub(_number_volume, text)
    text = _VOLUME_NO_OF.sub(_volume_of, text)
    return text


_NUMBER_WORDS = {w: i for i, w in enumerate(["zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve"])}
_NUMBER_WORD_TIME = re.compile(r"\b(" + "|".join(list(_NUMBER_WORDS)[1:]) + r")\s+(?=(?:h|hours?|days?|min|minutes?|weeks?|seconds?)\b)", re.I)

# Speed only: the whole-text rewrites above scan just the texts that hold a literal each match must
# contain (worked out from the pattern itself by protoact.nlp.guarded); every result is the pattern's own.
_SHORTHAND = tuple((guarded(p), r) for p, r in _SHORTHAND)
(_ABBREV_RE, _ABSORBANCE, _PER_WELL, _PLUS_SUPPLEMENT, _NUMBER_WORD_VOLUME, _VOLUME_NO_OF, _NUMBER_WORD_TIME,
 _SLASH_SETTINGS, _ARROW, _NEXT_DAY, _TIMES_SUFFIX, _EACH_AMOUNT, _GLOSS, _PLATE_VERB, _PER_VESSELS, _DROPWISE,
 _BACK_INTO, _ALIAS) = map(guarded, (
    _ABBREV_RE, _ABSORBANCE, _PER_WELL, _PLUS_SUPPLEMENT, _NUMBER_WORD_VOLUME, _VOLUME_NO_OF, _NUMBER_WORD_TIME,
    _SLASH_SETTINGS, _ARROW, _NEXT_DAY, _TIMES_SUFFIX, _EACH_AMOUNT, _GLOSS, _PLATE_VERB, _PER_VESSELS, _DROPWISE,
    _BACK_INTO, _ALIAS))


# ----------------------------------------------------------------- round 7: layout of bench notes
# rule bullet_step: a line opening with "- ", "* ", "• " or "– " is a step of its own (a bullet list is a
# numbered list without numbers).
_BULLET = re.compile(r"^\s*[-*•–]\s+(?=\S)")
# rule day_header: "Day 0 - isolation", "Day 1 (24 h later) - medium change", "Day 3:" on a line of their
# own are no step; from the second day header on, the next step starts with "After <interval>, " (the
# stated "(24 h later)" or the day difference), which the wait rules read as a culture time.
_DAY_HEADER = re.compile(r"^\s*(?:on\s+)?day\s+(?P<n>\d{1,3})\b(?P<rest>[^.;]*)$", re.I)
_LATER = re.compile(r"\(?\s*(?P<t>\d+(?:\.\d+)?\s*(?:h|hours?|days?|min|minutes?))\s+later\s*\)?", re.I)
# rule step_heading: a numbered line of at most 4 words with no quantity and no full stop, followed by
# lettered sub-steps "(a)", "a." is the title of a group ("1. Rinse and mince"), no instruction.
_SUB_MARK = re.compile(r"^\s*(?:\(\s*[a-z]\s*\)|[a-z][.)])\s+", re.I)


def _is_heading(body: str, next_line: str | None) -> bool:
    return (next_line is not None and bool(_SUB_MARK.match(next_line)) and len(body.split()) <= 4
            and not re.search(r"\d|[.;:,]", body))


def _day_interval(line: str, prev_day: int | None) -> tuple[int, str | None] | None:
    m = _DAY_HEADER.match(line)
    if not m or len(m.group("rest").split()) > 8:
        return None
    rest = m.group("rest").strip(" -–:")
    if rest and re.match(r"^(?:add|aspirate|remove|replace|change|seed|wash|rinse|transfer|centrifuge|observe)\b", rest, re.I):
        return None  # "Day 3: replace the medium ..." written inline stays a step (handled by the prefix rule)
    n = int(m.group("n"))
    later = _LATER.search(m.group("rest"))
    if prev_day is None and not later:
        return n, None
    if later:
        return n, later.group("t")
    d = n - prev_day
    return n, (f"{d} day" + ("s" if d != 1 else "")) if d > 0 else None


_TABLE_SEPARATOR = re.compile(r"^\|?\s*:?-{2,}:?\s*(?:\|\s*:?-{2,}:?\s*)+\|?$")
_EMPTY_CELL = re.compile(r"^(?:-+|–|—|n/?a|none|)$", re.I)
_STEP_HEADER = re.compile(r"^(?:step|no\.?|#|nr\.?)$", re.I)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


# a cell that opens with a verb the splitter knows ("Wash with PBS", "Remove medium")
_KNOWN_VERB_START = re.compile(r"^\s*(?:\w+ly\s+)?([A-Za-z]+)\b")
_VOLUME_HEADER = re.compile(r"^(?:volume|vol\.?|amount|quantity)(?:\s*\(.*\))?$", re.I)
# the verb (with its preposition) that a liquid's amount follows: "Rinse with" + "3 mL of DPBS"
_LIQUID_VERB_HEAD = re.compile(r"^\s*((?:add|aspirate|remove|dispense|transfer|pipette|pipet|seed|plate|pour|load|layer|"
                               r"(?:rinse|wash|neutrali[sz]e|dilute|top up|replace \w+|resuspend(?: \w+)?|cover)\s+(?:with|in))\s+)"
                               r"(?!\d)", re.I)


def _hold_cell(cells: list[str], hold_col: int | None) -> list[str]:
    """A column headed "Incubation" holds the row's incubation ("5 min, 37 °C" -> "incubate for 5 min at 37 °C"),
    unless the row's other cells name a run whose settings these are ("Centrifuge | 5 min, 300 x g"). (A column
    headed "Time" is not read so: a cycling programme lists times that no bench step holds.)"""
    if hold_col is None or hold_col >= len(cells) or not q.find_duration(cells[hold_col]):
        return cells
    if _RUN_BEFORE.search(" ".join(c for n, c in enumerate(cells) if n != hold_col)):
        return cells
    parts = [c.strip() for c in cells[hold_col].split(",")]
    times = [c for c in parts if q.find_duration(c)]
    temps = [c for c in parts if c not in times]
    out = list(cells)
    out[hold_col] = f"incubate for {' '.join(times)}" + (f" at {' '.join(temps)}" if temps else "")
    return out


def _volume_into_action(cells: list[str], volume_col: int | None, step_col: int | None,
                        reagent_col: int | None = None) -> list[str]:
    """A "Volume" column's amount belongs to the row's liquid, not to the last clause of the action
    cell: "Add TrypLE and incubate at 37 °C" | "1 mL" reads "Add 1 mL of TrypLE and incubate at 37 °C".
    Only when the action cell states no volume itself and opens with a verb that takes a liquid."""
    if volume_col is None or volume_col >= len(cells) or not q.find_volume(cells[volume_col]):
        return cells
    action_col = next((n for n, c in enumerate(cells) if n not in (step_col, volume_col) and not _EMPTY_CELL.match(c)), None)
    if action_col is None or q.find_volume(cells[action_col]):
        return cells
    m = _LIQUID_VERB_HEAD.match(cells[action_col])
    out = list(cells)
    if not m:
        # a column of reagents, no verb ("Trypsin-EDTA 0.25%" | "1 mL"): the row adds that amount of it
        first = _KNOWN_VERB_START.match(cells[action_col])
        if reagent_col != action_col or (first and is_known_verb(first.group(1).lower())):
            return cells
        out[action_col] = f"Add {cells[volume_col].strip()} of {cells[action_col].strip()}"
        out[volume_col] = ""
        return out
    out[action_col] = f"{m.group(1)}{cells[volume_col].strip()} of {cells[action_col][m.end():]}"
    out[volume_col] = ""
    return out


# a header row: three or more short cells naming columns, no number among them ("Step | Action | Volume | Notes")
_HEADER_CELL = re.compile(r"^[A-Za-z][A-Za-z /().#-]{0,30}$")


def _is_header_row(line: str) -> bool:
    cells = _cells(line)
    return line.count("|") >= 2 and len(cells) >= 3 and all(_HEADER_CELL.match(c) for c in cells) and \
        any(_STEP_HEADER.match(c) or _VOLUME_HEADER.match(c) or re.match(r"^(?:action|operation|instruction|procedure|"
                                                                            r"description|reagent|time|temperature)s?$", c, re.I)
            for c in cells)


def _table_rows(lines: list[str]) -> dict[int, tuple[str | None, str]]:
    """Line index -> (step label, step text) for the lines of markdown tables (a header row, a
    separator row, data rows; or a header row that names its columns and data rows, no separator). A data row reads as its non-empty cells in column order ("Add trypsin
    to each well, 0.5 mL, 4 min at 37 °C"); a column headed "Step" gives the label. The header and
    separator rows give no step (empty text)."""
    rows: dict[int, tuple[str | None, str]] = {}
    for k, line in enumerate(lines):
        if k in rows:
            continue
        if _TABLE_SEPARATOR.match(line) and k > 0 and "|" in lines[k - 1]:
            header, first = _cells(lines[k - 1]), k + 1
            rows[k - 1] = (None, "")

            def is_row(row: str) -> bool:
                return row.startswith("|") and row.count("|") >= 2
        elif _is_header_row(line) and k + 1 < len(lines) and 2 <= len(_cells(lines[k + 1])) <= len(_cells(line)):
            # a table typed without its separator row ("Step | Action | Volume" and "1 | Add ... | 90 µL" below)
            header, first = _cells(line), k + 1

            def is_row(row: str, width: int = len(_cells(line))) -> bool:
                return "|" in row and 2 <= len(_cells(row)) <= width
        else:
            continue
        rows[k] = (None, "")
        step_col = next((j for j, h in enumerate(header) if _STEP_HEADER.match(h)), None)
        volume_col = next((j for j, h in enumerate(header) if _VOLUME_HEADER.match(h)), None)
        reagent_col = next((j for j, h in enumerate(header) if re.match(r"^(?:reagents?|solutions?|liquids?|media|medium|buffers?)$", h, re.I)), None)
        hold_col = next((j for j, h in enumerate(header) if re.match(r"^(?:incubation|incubation time|hold|holding time)(?:\s*\(.*\))?$", h, re.I)), None)
        j = first
        while j < len(lines) and is_row(lines[j]):
            cells = _cells(lines[j])
            label = cells[step_col] if step_col is not None and step_col < len(cells) else None
            cells = _volume_into_action(cells, volume_col, step_col, reagent_col)
            cells = _hold_cell(cells, hold_col)
            body = ", ".join(c for n, c in enumerate(cells) if n != step_col and not _EMPTY_CELL.match(c))
            rows[j] = (label if label and re.fullmatch(r"\w{1,4}", label) else None, body)
            j += 1
    return rows


def split_protocol(text: str, line_spans: list[tuple[int, int]] | None = None) -> ProtocolText:
    """Initial-state line and numbered steps. Unnumbered paragraphs are steps too. `line_spans`
    gives, for each non-blank line of `text`, its span in the original text (for provenance)."""
    initial: str | None = None
    steps: list[tuple[str, str]] = []
    current_label: str | None = None
    current = None
    current_lines: list[str] = []
    auto = 0
    prev_day: int | None = None
    pending: str | None = None  # "After 24 h, " for the step after a day header

    step_lines: list[tuple[tuple[int, int], ...]] = []
    current_spans: list[tuple[int, int]] = []
    initial_span: tuple[int, int] | None = None

    def flush() -> None:
        nonlocal current_lines, current_label, current_spans
        if current_lines:
            steps.append((current_label or "", " ".join(current_lines).strip()))
            step_lines.append(tuple(current_spans))
        current_lines = []
        current_spans = []

    lines = [raw.strip() for raw in text.split("\n") if raw.strip()]
    spans = line_spans if line_spans is not None and len(line_spans) == len(lines) else [(0, 0)] * len(lines)
    table_rows = _table_rows(lines)
    for i, line in enumerate(lines):
        if i in table_rows:  # a markdown table: each data row is one step, never joined with the next
            flush()
            label, body = table_rows[i]
            if body:
                auto += 1
                current_label, current_lines, current_spans = label or auto_label(auto), [body], [spans[i]]
                flush()
            continue
        if initial is None and not steps and not current_lines and (m := _INITIAL.match(line)):
            initial = line[m.end():].strip()
            initial_span = spans[i]
            continue
        if (day := _day_interval(line, prev_day)) is not None:
            flush()
            prev_day, interval = day
            if interval:
                pending = f"After {interval}, "
            continue
        if (b := _BULLET.match(line)):
            flush()
            auto += 1
            current_label = auto_label(auto)
            current_lines = [(pending or "") + line[b.end():]]
            current_spans = [spans[i]]
            pending = None
            continue
        m = _STEP_MARK.match(line)
        if m:
            flush()
            body = line[m.end():]
            if _is_heading(body, lines[i + 1] if i + 1 < len(lines) else None):
                continue
            current_label = m.group(1) or m.group(2) or m.group(3) or m.group(4)
            if pending:
                body = pending + body[:1].lower() + body[1:]
                pending = None
            current_lines = [body]
            current_spans = [spans[i]]
        else:
            # (a line opened by emphasis marks, "***Do not ...", "**Note**", starts its own sentence)
            if current_lines and not line.lstrip("*_ ")[:1].isupper():
                current_lines.append(line)
                current_spans.append(spans[i])
            else:
                flush()
                auto += 1
                current_label = current_label if current_lines else auto_label(auto)
                current_lines = [line]
                current_spans = [spans[i]]
    flush()
    del current
    kept = [k for k, (_lab, st) in enumerate(steps) if st]
    return ProtocolText(initial_state=initial, steps=[steps[k] for k in kept], step_lines=[step_lines[k] for k in kept],
                        initial_span=initial_span)


_WHEN = re.compile(r"^(?:when|once|after|until|as soon as|if|unless)\s+(.+?),\s*(.+)$", re.I)
# rule observable_state_condition: only a condition about the state of the cells or tissue ("when the
# cells become rounded") is a checkpoint; "after washing", "after the final rinse", "after filtration"
# merely sequence the steps and must not become a microscope check.
_STATE_SUBJECT = re.compile(r"\b(?:cells?|tissues?|fragments?|particles?|pieces?|monolayer|halo|confluen\w*|clump\w*|cluster\w*|colon(?:y|ies)|sphere\w*|outgrowth)\b", re.I)


_STATE_VERB = re.compile(r"\b(?:become|becomes|became|detach\w*|round\w*|reach\w*|adher\w*|attach\w*|grow\w*|grown|appear\w*|float\w*|observed|visible|spread\w*)\b", re.I)


def is_state_condition(text: str) -> bool:
    return bool(_STATE_SUBJECT.search(text) or _STATE_VERB.search(text)) and not re.search(r"\b(?:cultured|incubat\w*|frozen|freezing|thaw\w*)\b.*\bfor\b", text, re.I)


# rule numbered_label: "Wash #2: leave 1 min on the bench", "Day 3: Replace the medium", "Treatment B: ...": a label that
# numbers a repeated part names it; the instruction after the colon is what is done (the label is no wash of its own)
_NUMBERED_LABEL = re.compile(r"^(?!(?:Repeat|See|Go|Return|Proceed|Continue|Refer|Perform|Follow)\b)(?:[A-Z][A-Za-z-]*\s*){1,2}(?:#\s*\d+[a-z]?|\d+[a-z]?|[A-Z])\s*[:：]\s*(?=[A-Z])")


def strip_numbered_label(text: str) -> str:
    return _NUMBERED_LABEL.sub("", text)


_CYCLE_HEADER = re.compile(r"^(?:wash|rinse)\w*(?:\s+(?:the|them|it|cells?|pellet|cell pellet|[\w-]+\s+cells))*\s*[:：]\s*", re.I)


_PROCEED_IF = re.compile(r"(?:^|,\s*)(?:then\s+)?(?:proceed|continue|go on)\b[^,]*?\bif\s+(.+)$", re.I)


# ----------------------------------------------------------------- round 6: passive voice and prose
# rule passive_to_imperative: "The cells were pelleted at 300 x g", "the pellet was taken up in 10 mL of
# medium", "the supernatant is poured off" say the same as the imperative ("centrifuge the cells ...",
# "resuspend the pellet in ...", "pour off the supernatant"); the clause is rewritten so one set of
# recognisers reads both. Participle -> imperative verb (phrasal participles first).
_PARTICIPLES = {
    "taken up": "resuspend", "taken out": "take", "poured": "pour", "pipetted": "pipette", "withdrawn": "aspirate", "picked up": "resuspend", "poured off": "pour off", "decanted off": "discard", "drawn off": "aspirate",
    "passed": "filter", "strained": "filter", "filtered": "filter", "sieved": "filter",
    "spun down": "centrifuge", "spun": "centrifuge", "pelleted": "centrifuge", "centrifuged": "centrifuge",
    "removed": "remove", "discarded": "discard", "aspirated": "aspirate", "decanted": "discard",
    "collected": "collect", "harvested": "harvest", "transferred": "transfer", "moved": "move", "placed": "place",
    "returned": "return", "resuspended": "resuspend", "re-suspended": "resuspend", "suspended": "resuspend",
    "washed": "wash", "rinsed": "rinse", "added": "add", "dispensed": "dispense", "aliquoted": "aliquot",
    "counted": "count", "seeded": "seed", "plated": "seed", "cultured": "culture", "incubated": "incubate",
    "digested": "digest", "minced": "mince", "chopped": "chop", "diced": "dice", "cut": "cut",
    "diluted": "dilute", "mixed": "mix", "triturated": "triturate", "shaken": "shake", "swirled": "swirl",
    "inspected": "observe", "examined": "examine", "checked": "check", "observed": "observe", "viewed": "observe",
    "measured": "measure", "read": "measure", "stored": "store", "frozen": "freeze", "thawed": "thaw",
    "stopped": "stop", "neutralised": "neutralise", "neutralized": "neutralise", "quenched": "quench",
    "layered": "layer", "overlaid": "overlay", "replaced": "replace", "changed": "change", "refreshed": "refresh",
    "stained": "stain", "loaded": "load", "filled": "fill", "covered": "cover", "kept": "keep", "left": "leave",
    "maintained": "culture", "grown": "culture", "put": "put", "agitated": "agitate",
    "air-dried": "air-dry", "air dried": "air-dry", "dried": "dry", "dissolved": "dissolve", "precipitated": "precipitate",
    "heated": "heat", "cooled": "cool", "chilled": "chill", "vortexed": "vortex", "inverted": "invert",
    "eluted": "elute", "sonicated": "sonicate", "homogenised": "homogenise", "homogenized": "homogenize",
    "inoculated": "inoculate", "boiled": "boil", "lysed": "lyse", "extracted": "extract", "treated": "treat",
    "fixed": "fix", "blocked": "block", "detached": "detach", "dissociated": "dissociate", "trypsinised": "trypsinise",
    "trypsinized": "trypsinize", "exposed": "expose",
}
_PART_ALT = "|".join(sorted((re.escape(k).replace(r"\ ", r"\s+") for k in _PARTICIPLES), key=len, reverse=True))
_BE = r"(?:was|were|is|are|got|gets|get)"
_ADV = r"(?:(?:then|first|again|subsequently|immediately|gently|carefully|slowly|briefly|thoroughly|finally|also|next|quickly|further|once|twice|thrice|[a-z]{3,}ly)\s+)*"
_PASSIVE = re.compile(r"^(?P<pre>(?:then|next|finally|first|subsequently|afterwards)\s+)?(?P<subj>(?!(?:after|when|once|if|until|as|before|while)\b)"
                      r"(?:[^\s,;]+\s+){0,12}?)" + _BE + r"\s+(?P<adv>" + _ADV + r")(?P<part>" + _PART_ALT + r")\b(?!\s+(?:to be|as|by the time)\b)(?P<rest>.*)$", re.I)
# an elided subject after a split ("... and was spun at 300 × g", "..., seeded into a new dish")
_ELIDED = re.compile(r"^(?:then\s+)?(?:" + _BE + r"\s+)?(?P<adv>" + _ADV + r")(?P<part>" + "|".join(
    sorted((re.escape(k).replace(r"\ ", r"\s+") for k in _PARTICIPLES if k.split()[0].endswith(("ed", "un", "en"))), key=len, reverse=True))
    + r")\b(?P<rest>.*)$", re.I)
_ELIDED_NEEDS_BE = re.compile(r"^(?:then\s+)?" + _BE + r"\s+", re.I)
_KEEP_ADVERB = re.compile(r"\b(?:once|twice|thrice|gently|carefully|slowly|briefly|thoroughly)\b", re.I)


# imperative verbs known to the splitter and the passive rewrite: the learned clause-opening verbs of
# WLP train and the participle table's verbs (a gerund is rewritten only into one of these)
_KNOWN_VERBS = frozenset(coordinated_verbs()) | frozenset(run_on_verbs()) | frozenset(v.split()[0] for v in _PARTICIPLES.values())


def is_known_verb(word: str) -> bool:
    return word in _KNOWN_VERBS


def gerund_to_imperative(word: str) -> str | None:
    """"adding" -> "add", "placing" -> "place", "spinning" -> "spin": the known imperative verb the
    gerund is formed from, or None when none is known (no guessed verb)."""
    low = word.lower()
    if not low.endswith("ing") or len(low) < 6:
        return None
    stem = low[:-3]
    candidates = [stem, stem + "e"] + ([stem[:-1]] if len(stem) > 2 and stem[-1] == stem[-2] else [])
    return next((v for v in candidates if v in _KNOWN_VERBS), None)


# rule means_is_the_operation: "<goal> ... by <gerund> ...": the words after "by" name the operation
# done ("by adding 2 mL of ethanol", "by gently inverting the tube"); what comes before is its purpose
_MEANS = re.compile(r"\bby\s+(?:(?:gently|carefully|slowly|briefly|repeatedly|vigorously|quickly|thoroughly|\w+ly)\s+)?"
                    r"(?P<gerund>[A-Za-z]+ing)\b(?P<rest>.*)$", re.I)


def means_text(text: str) -> str | None:
    """The operation a clause states by its means ("precipitate the DNA by adding 2 mL of ethanol to the
    lysate" -> "add 2 mL of ethanol to the lysate"), or None when it states none."""
    m = _MEANS.search(text)
    if not m:
        return None
    verb = gerund_to_imperative(m.group("gerund"))
    rest = m.group("rest").strip()
    return f"{verb} {rest}".strip() if verb else None


# "... by adding 0.5 mL of buffer and centrifuging for 1 min": each coordinated gerund of a means is an operation
_MEANS_AND = re.compile(r"\s+and\s+(?:then\s+)?(?:(?:gently|carefully|slowly|briefly|\w+ly)\s+)?(?P<gerund>[A-Za-z]+ing)\b", re.I)


def _coordinated_means(sentence: str) -> str:
    """"wash the column by adding 0.5 mL of buffer and centrifuging for 1 min" -> "wash the column by adding
    0.5 mL of buffer, then centrifuge for 1 min": the gerunds after the first become clauses of their own."""
    m = _MEANS.search(sentence)
    if not m:
        return sentence
    out, last = [sentence[:m.end("gerund")]], m.end("gerund")
    for more in _MEANS_AND.finditer(sentence, m.end("gerund")):
        verb = gerund_to_imperative(more.group("gerund"))
        if verb is None:
            continue
        out += [sentence[last:more.start()], f", then {verb}"]
        last = more.end()
    return "".join(out) + sentence[last:]


def _imperative(part: str, subj: str, adv: str, rest: str) -> str:
    part = re.sub(r"\s+", " ", part.lower())
    verb = _PARTICIPLES[part]
    if part == "taken out":  # "the flask was taken out of the incubator" -> "take the flask out of ..."
        rest = "out " + rest.strip()
    kept = " ".join(w for w in adv.split() if _KEEP_ADVERB.match(w))
    subj = re.sub(r"^(The|A|An|All|Both|Each)\b", lambda m: m.group(1).lower(), subj.strip())
    return " ".join(x for x in (verb, subj, kept, rest.strip()) if x)


def passive_to_imperative(text: str) -> str:
    """rule passive_to_imperative (see _PARTICIPLES): one clause, passive -> imperative; else unchanged."""
    t = text.strip()
    # rule brought_to_density: "cells were then brought to 4 × 10^5 per mL" dilutes
    m = re.match(r"^(?P<subj>(?:[^\s,;]+\s+){0,6}?)" + _BE + r"\s+(?:then\s+)?(?:brought|adjusted|diluted)\s+(?:up\s+)?to\s+(?P<rest>.*)$", t, re.I)
    if m and q.find_density(m.group("rest")):
        subj = re.sub(r"^(The|A|An|All|Both|Each)\b", lambda x: x.group(1).lower(), m.group("subj").strip())
        return f"dilute {subj} to {m.group('rest')}".replace("  ", " ")
    # rule narrative_first_person: "We then transferred the upper phase to a fresh tube" is the step
    # "transfer the upper phase to a fresh tube" (lab-book and methods-section prose)
    m = _NARRATIVE.match(t)
    if m and m.group("part").lower() in _PARTICIPLES:
        return f"{_PARTICIPLES[m.group('part').lower()]} {m.group('rest').strip()}".strip()
    m = _PASSIVE.match(t)
    if m and m.group("subj").strip():
        pre = (m.group("pre") or "").strip()
        out = _imperative(m.group("part"), m.group("subj"), m.group("adv"), m.group("rest"))
        return (pre + " " + out).strip() if pre.lower() in ("then", "finally", "next") else out
    m = _ELIDED.match(t)
    if m and (_ELIDED_NEEDS_BE.match(t) or not re.match(r"^(?:cut|put|read|left|kept)\b", t, re.I)):
        return _imperative(m.group("part"), "", m.group("adv"), m.group("rest"))
    return text


_NARRATIVE = re.compile(r"^(?:we|i)\s+(?:then\s+|next\s+|first\s+|finally\s+|subsequently\s+|also\s+|carefully\s+|gently\s+)*"
                        r"(?P<part>[a-z]+(?:\s+(?:up|out|off|down))?)\b(?P<rest>.*)$", re.I)


# rule passive_coordination: prose chains passive verbs: "... was collected into a tube and was spun at
# 300 × g, after which the supernatant was discarded", "taken up in 4 mL of medium, seeded into a dish,
# and cultured at 37 °C" -- each participle (with or without its auxiliary) starts a clause
_UNAMBIGUOUS = [k for k in _PARTICIPLES if k not in ("cut", "put", "read", "left", "kept")]
_UNAMB_ALT = "|".join(sorted((re.escape(k).replace(r"\ ", r"\s+") for k in _UNAMBIGUOUS), key=len, reverse=True))
_PASSIVE_SPLIT = re.compile(
    # "... and was spun at", "..., and cultured at", "..., seeded into"
    r",?\s+and\s+(?=" + _BE + r"\s+" + _ADV + r"(?:" + _PART_ALT + r")\b)|,\s*after which\s+|,\s*whereupon\s+|"
    r"(?:,\s+(?:and\s+)?|\s+and\s+)(?=(?:then\s+)?" + _ADV + r"(?:" + _UNAMB_ALT + r")\s+(?:into|in|at|to|with|for|onto|on|through|from|off|under|by|overnight|again|twice|once|down)\b)|"
    # "..., and the supernatant is poured off", "... and 8 mL of the diluted suspension was seeded"
    r"(?:,\s+and\s+|\s+and\s+|,\s+)(?=(?:(?!that\b|which\b|who\b|and\b)[^\s,;]+\s+){1,9}?" + _BE + r"\s+" + _ADV + r"(?:" + _PART_ALT + r")\b)", re.I)
# rule purpose_clause_dropped: "... so that cells caught in the mesh are not lost" gives a reason, no step
_PURPOSE = re.compile(r",?\s+(?:so that|so as to|in order to|to ensure|to make sure|to avoid|to prevent|to collect any|so no)\b.*?(?=,?\s*(?:and\s+)?then\s+|;|$)", re.I)
# rule finding_is_observed_state: "The culture was found to be dense, with ..." / "the cells appeared
# rounded" right after an inspection is what the inspection showed: the checkpoint of that observation
_FINDING = re.compile(r"^(?:the\s+)?(?P<subj>(?:[\w-]+\s+){0,3}?(?:cells?|culture|monolayer|tissue|pellet))\s+(?:was|were|is|are)\s+"
                      r"(?:found|seen|observed|confirmed|noted|judged|shown)\s+to\s+(?:be\s+|have\s+)?(?P<state>.+)$", re.I)
# rule each_wash_spells_the_cycle: "The pellet is washed twice with 5 mL of PBS; in each wash the cells are
# resuspended ..., spun ..., and the supernatant is removed" -- the count sentence names the liquid, the
# "in each wash" sentence the cycle
_EACH_WASH = re.compile(r"^(?P<head>.*?\b(?:wash|rinse)\w*\b.*?)[;:]\s*(?:in|during|for)\s+each\s+(?:wash|rinse|cycle|round)\s*,?\s*(?P<body>.+)$", re.I)


def _each_wash(sentence: str) -> str | None:
    m = _EACH_WASH.match(sentence)
    if not m:
        return None
    head = passive_to_imperative(m.group("head").strip(" ,;"))
    times = q.repeat_total(head)
    vol = q.find_volume(head)
    lm = re.search(r"\b(?:with|in)\s+((?:\d+(?:\.\d+)?\s*(?:mL|μL)\s+of\s+)?.+)$", head, re.I)
    liquid = lx_liquid(lm.group(1)) if lm else None
    if not liquid:
        return None
    amount = liquid if re.match(r"\d", liquid) or not vol else f"{vol[:-2]} {vol[-2:]} of {liquid}"
    # the body's "in the PBS" is the liquid the head just named: no second addition
    body = re.sub(r"\s+in\s+the\s+(?:same\s+)?" + re.escape(liquid.split()[-1]) + r"\b", "", m.group("body").strip(), flags=re.I)
    out = f"Wash the cells: add {amount}, {body}"
    if times and times > 1:
        out += f". Wash {times} times in total"
    return out


def _passive_split(sentence: str) -> list[str]:
    """Split only where a passive clause starts (the first piece may be active: "Spin, and the pellet is ...")."""
    if not re.search(r"\b" + _BE + r"\s+" + _ADV + r"(?:" + _PART_ALT + r")\b", sentence, re.I) and not _ELIDED.match(sentence.strip()):
        return [sentence]
    return [p for p in _PASSIVE_SPLIT.split(sentence) if p and p.strip(" ,.;")]


def lx_liquid(text: str) -> str | None:
    text = re.sub(r"\s+(?:once|twice|thrice|\d+\s*times|\w+\s+times)\b.*$", "", text.strip(" .,;"))
    return text or None


def make_clause(step: str, text: str, condition: str | None = None, source: tuple[tuple[int, int], ...] = ()) -> Clause:
    text = text.strip(" ,.;")
    read = q.without_examples(q.first_alternative(text))  # "at 16 °C overnight or at room temperature for 2 h": one choice, not a mix
    return Clause(step=step, text=text, condition=condition, source=source, volume=q.find_volume(read),
                  volumes=tuple(q.find_volumes(read)), force=q.find_force(read), speed=q.find_speed(read),
                  duration=q.find_duration(read), temperature=q.find_temperature(read), co2=q.find_co2(read),
                  density=q.find_density(read), wavelength=q.find_wavelength(read), mesh=q.find_mesh(read),
                  size=q.find_size(read), times=q.repeat_total(text))


def _sentence_ends(text: str, pos: int = 0) -> list[re.Match[str]]:
    """The sentence breaks of `text` that are not inside a bracket: "(30 mL of NaCl; 160 µL of Tween)"
    is one aside, not two sentences (a bracket opened and never closed does not count)."""
    out = []
    return [m for m in _SENTENCE_END.finditer(text, pos) if not _inside_bracket(text, m.start(), m.end())]


def _inside_bracket(text: str, start: int, end: int) -> bool:
    before = text[:start]
    opened = before.rfind("(")
    return opened >= 0 and before.rfind(")") < opened and ")" in text[end:]


def _split_clause_text(text: str) -> list[str]:
    """`_CLAUSE_SPLIT.split`, except at a semicolon inside a bracket (a list of components, "(30 mL of
    NaCl; 160 µL of Tween)", is no sequence of operations)."""
    pieces, pos = [], 0
    for m in _CLAUSE_SPLIT.finditer(text):
        if m.group().startswith(";") and _inside_bracket(text, m.start(), m.end()):
            continue
        pieces.append(text[pos:m.start()])
        pos = m.end()
    return [*pieces, text[pos:]]


def _split_sentences(text: str) -> list[str]:
    pieces, pos = [], 0
    for m in _sentence_ends(text):
        pieces.append(text[pos:m.start()])
        pos = m.end()
    return [*pieces, text[pos:]]


def sentence_spans(original: str, line: tuple[int, int]) -> list[tuple[int, int]]:
    """The sentences of one line of the original text, as spans (the units `sentences` records)."""
    start, end = line
    body = original[start:end]
    out = []
    pos = 0
    mark = _STEP_MARK.match(body) or _BULLET.match(body) or _INITIAL.match(body)
    skip = mark.end() if mark else 0
    for m in _sentence_ends(body, skip):
        out.append((pos, m.start()))
        pos = m.end()
    out.append((pos, len(body)))
    spans = []
    for a, b in out:
        piece = body[a:b]
        lead = len(piece) - len(piece.lstrip())
        trail = len(piece.rstrip())
        if trail > lead:
            spans.append((start + a + lead, start + a + trail))
    return spans or [line]


_ALIGN_WORD = re.compile(r"[a-z]{3,}")


def _aligned_sources(pieces: list[str], sources: list[tuple[tuple[int, int], ...]], text: str | None) -> list[tuple[tuple[int, int], ...]]:
    """The source spans of each sentence where the step's sentences as read (normalised: "One millilitre
    aliquots" is "1 mL aliquots", which may end no sentence) and the sentences of the original text do not
    pair one to one: each piece takes, in order, the original sentences whose words it shares (a piece that
    joins two sentences takes both). Without words to go by, every piece takes the whole step."""
    whole = tuple(sp for src in sources for sp in src)
    if text is None or len(sources) < 2:
        return [whole] * len(pieces)
    words = [set(_ALIGN_WORD.findall(" ".join(text[a:b] for a, b in src).lower())) for src in sources]
    out: list[tuple[tuple[int, int], ...]] = []
    j = 0
    for piece in pieces:
        own = set(_ALIGN_WORD.findall(piece.lower()))
        taken: list[tuple[int, int]] = []
        while j < len(sources) and own and len(own & words[j]) >= max(1, len(words[j]) // 2):
            taken.extend(sources[j])
            own -= words[j]
            j += 1
        out.append(tuple(taken) or whole)
    return out if j == len(sources) else [whole] * len(pieces)


def split_clauses(step: str, text: str, sources: list[tuple[tuple[int, int], ...]] | None = None,
                  original: str | None = None) -> list[Clause]:
    """`sources`: one span tuple per sentence of `text` (or one for the whole step), for provenance, as
    spans of `original` (the protocol text as given)."""
    out: list[Clause] = []
    sentences = []
    pieces = _split_sentences(text)
    if sources is None:
        sources = [()]
    per = sources if len(sources) == len(pieces) else _aligned_sources(pieces, sources, original)
    for sentence, src in zip(pieces, per, strict=True):
        ew = _each_wash(sentence.strip())
        sentences.extend((x, src) for x in (_split_sentences(ew + ".") if ew else [sentence]))
    for sentence, source in sentences:
        def make_clause(step: str, text: str, condition: str | None = None, _src: tuple = source) -> Clause:
            return _make_clause(step, text, condition, _src)

        sentence = _PURPOSE.sub("", sentence.strip().rstrip(".")).strip()
        sentence = _NUMBERED_LABEL.sub("", sentence)
        if not sentence:
            continue
        fm = _FINDING.match(sentence.strip(" ."))
        if fm and out and re.search(r"microscop|observ|inspect|examin|check", out[-1].low):
            prev = out[-1]
            out[-1] = make_clause(prev.step, prev.text, prev.condition or f"the {fm.group('subj')} {'are' if fm.group('subj').endswith('s') else 'is'} {fm.group('state')}")
            continue
        sentence = re.sub(r"\b(" + _BE + r")\s+then\s+", r"\1 ", sentence, flags=re.I)
        condition = None
        m = _WHEN.match(sentence)
        if m and q.find_duration(m.group(1)) and _WHEN.match(m.group(2)):
            # rule time_then_state: "After 5 days, when the cells ..., replace ..." is a wait clause
            # ("After 5 days") followed by a state condition on the rest
            out.append(make_clause(step, sentence[:m.start(2)]))
            sentence = m.group(2)
            m = _WHEN.match(sentence)
        branch = None
        if m and not q.find_duration(m.group(1)):
            condition, sentence = m.group(1), m.group(2)
            if not is_state_condition(condition):
                if _IF.match(m.group(0)):
                    branch = condition
                condition = None
        # rule cycle_header: "Wash the cells: add 10 mL of PBS, resuspend, centrifuge ..." -- the words
        # before the colon name the cycle the following clauses spell out; they are no step of their own
        hm = _CYCLE_HEADER.match(sentence)
        header = None
        if hm and _CLAUSE_SPLIT.search(sentence[hm.end():]):
            header, sentence = sentence[:hm.end()].strip(" :"), sentence[hm.end():]
            out.append(make_clause(step, "cycle start: " + header))
        sentence = _coordinated_means(sentence)
        parts = [passive_to_imperative(x) for p in _passive_split(sentence) for x in _rejoin_moves(_split_clause_text(p)) if x and x.strip(" ,.;")]
        split = [y for x in parts for y in _before_next(x)]
        parts, ahead = [x for x, _ in split], {i for i, (_, later) in enumerate(split) if later}
        # rule proceed_if_state: "..., go on only when the cells look
        # rounded" makes the stated cell state the checkpoint of an observation
        for i, part in enumerate(parts):
            pm = _PROCEED_IF.search(part.strip(" ,.;:"))
            if pm and is_state_condition(pm.group(1)):
                head = part.strip(" ,.;:")[: pm.start()].strip(" ,")
                before = parts[:i] + ([head] if head else [])
                out.extend(make_clause(step, x, condition if j == 0 else None) for j, x in enumerate(before))
                parts, condition = ["observe the cells"] + parts[i + 1:], pm.group(1)
                break
        kept_portion = {k for k in range(len(parts) - 1)
                        if _MEASURED_SUPERNATANT.match(parts[k].strip()) and _MIXED_NEXT.match(parts[k + 1].strip())}
        for i, part in enumerate(parts):
            clause = make_clause(step, part, condition if i == 0 else None)
            if i in kept_portion or i - 1 in kept_portion:
                clause = replace(clause, withheld="a measured portion of the supernatant is taken to be mixed with another "
                                                  "liquid, in a vessel the text does not name: it is not discarded, and where "
                                                  "the mixture is made is not guessed")
            trailing = _TRAILING_IF.search(part)
            if trailing and (part[:trailing.start()].count("(") > part[:trailing.start()].count(")")
                             or _IF_IS_WHETHER.search(part[:trailing.start() + 1])):
                trailing = None  # an aside in brackets ("(in the cold room if possible)"), or "see if" = whether
            if branch or (trailing and not is_state_condition(trailing.group(1))):
                clause = replace(clause, branch=branch or trailing.group(1))
            if i in ahead:
                clause = replace(clause, refers_ahead=True)
            out.append(clause)
    return out


# rule before_the_next: "leave 3 min before centrifugation at 12,000 g for 15 min": what is done before is
# the clause, and an operation after "before" / "prior to" that states its own settings is the next clause
# (its settings are its own, not the wait's). One that states none ("sit 2 min before centrifugation")
# points at a later step that says how: it is a clause of its own that is recorded as not read and never
# run, so that the wait's time is not the spin's and no second run is made of it.
_BEFORE_NEXT = re.compile(r",?\s+(?:before|prior\s+to)\s+(?P<word>[a-z]+)\b(?P<rest>.*)$", re.I)
_NOMINAL_OPERATIONS = {"centrifugation": "centrifuge", "incubation": "incubate", "digestion": "digest",
                       "filtration": "filter", "elution": "elute", "resuspension": "resuspend", "sonication": "sonicate"}


def _before_next(part: str) -> list[tuple[str, bool]]:
    """(clause text, whether it only points at a later step) for the clause and what it is done before."""
    m = _BEFORE_NEXT.search(part)
    if not m or not part[:m.start()].strip(" ,"):
        return [(part, False)]
    verb = _NOMINAL_OPERATIONS.get(m.group("word").lower()) or gerund_to_imperative(m.group("word"))
    if verb is None:
        return [(part, False)]
    rest = m.group("rest")
    if not q.find_quantities(rest):
        return [(part[:m.start()], False), (part[m.start():].strip(" ,"), True)]
    return [(part[:m.start()], False), (f"{verb}{rest}", False)]


# "take off 15 µl of the supernatant and mix it with dye": that portion is kept (a sample of it)
_MEASURED_SUPERNATANT = re.compile(r"^(?:\w+ly\s+)?(?:remove|take(?:\s+off)?|withdraw|draw(?:\s+off)?)\s+(?:off\s+)?(?:~\s*|about\s+)?"
                                   r"\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml)\s+(?:of\s+)?(?:the\s+)?(?:[\w-]+\s+)?supernatant\b", re.I)
_MIXED_NEXT = re.compile(r"^(?:and\s+|then\s+)*(?:mix|combine|dilute)\w*\s+(?:it\s+|them\s+)?(?:with|in|into)\b", re.I)
_IF = re.compile(r"^(?:if|unless)\b", re.I)
_IF_IS_WHETHER = re.compile(r"\b(?:see|check\w*|determine|test|observe|examine|confirm|verify|assess|know|tell|monitor|ask)\s*$", re.I)
# "..., spin again if the pellet is loose", "repeat if necessary": a branch after the instruction
_TRAILING_IF = re.compile(r"(?:,\s*|\s+)(?:only\s+)?(?:if|unless)\s+(?!so\b)(.+)$", re.I)


_TAKEN_FROM = re.compile(r"^(?:\w+ly\s+)?(?:(?:take|remove|lift|retrieve|get)\b.*\b(?:out of|from)\b|"
                         r"(?:take|remove|withdraw|draw)\s+(?:~\s*|about\s+)?\d+(?:[.,]\d+)?\s*(?:mL|ml|μL|µL|uL|ul|µl|μl)\s+of\b|"
                         r"(?:aspirate|collect|draw|withdraw|pick up|harvest)\b)", re.I)
_PUT_IT = re.compile(r"^(?:\w+ly\s+)?(?:put|place|transfer|move|set|dispense|add|pour|load|return)\s+(?:it|them)\b", re.I)


def _rejoin_moves(parts: list[str]) -> list[str]:
    """"Take the vial out of the tank and put it into the bath", "aspirate the ring of cells and
    transfer it to a tube": one thing taken and put somewhere is one move (the "it" is what was
    taken), so the split at "and put" / "and transfer" is undone."""
    out: list[str] = []
    for part in parts:
        if out and _PUT_IT.match(part.strip()) and _TAKEN_FROM.match(out[-1].strip()):
            out[-1] = f"{out[-1]} and {part.strip()}"
            continue
        out.append(part)
    return out


_make_clause = make_clause


def _line_spans(text: str) -> list[tuple[int, int]]:
    """Spans of the non-blank lines of `text` (stripped), in order."""
    spans = []
    pos = 0
    for line in text.splitlines(keepends=True):
        body = line.rstrip("\r\n")
        if body.strip():
            lead = len(body) - len(body.lstrip())
            spans.append((pos + lead, pos + len(body.rstrip())))
        pos += len(line)
    return spans


def auto_label(n: int) -> str:
    """The label of a step the text does not number itself (an unmarked line, a bullet, a table row):
    never equal to a number the text writes, so that "repeat steps 3-4" is resolved only against the
    text's own numbering."""
    return f"#{n}"


def read_protocol_spans(text: str) -> tuple[ProtocolText, list[Clause]]:
    """The protocol structure and its clauses, each clause carrying the span of the original
    sentence (or line) it was read from. Normalisation works on the whole text; when it keeps the
    lines (the usual case) line i of the normalised text is line i of the original, otherwise the
    lines are normalised one by one so that the correspondence holds."""
    originals = _line_spans(text)
    norm = normalise(text)
    if len([x for x in norm.split("\n") if x.strip()]) != len(originals):
        norm = "\n".join(normalise(text[a:b]) for a, b in originals)
    norm_lines = [x for x in norm.split("\n") if x.strip()]
    spans = originals if len(norm_lines) == len(originals) else None
    parsed = split_protocol(norm, spans)
    clauses: list[Clause] = []
    for (label, body), lines in zip(parsed.steps, parsed.step_lines or [()] * len(parsed.steps), strict=True):
        units = tuple(tuple([u]) for ln in lines for u in sentence_spans(text, ln) if ln != (0, 0))
        clauses.extend(split_clauses(label, body, list(units) if units else [tuple(lines)], text))
    return parsed, expand_component_lists(clauses)


def read_protocol(text: str) -> tuple[str | None, list[Clause]]:
    parsed, clauses = read_protocol_spans(text)
    return parsed.initial_state, clauses


# A reaction set up from a list: "combine the following in a PCR tube: 10 µL A; 5 µL B", or "Add to
# each well:" over lines "- 50 µL A", "- 2 µL B". The lead names no liquid of its own; each entry states
# one amount and one name (either order). Each entry is one addition into the lead's destination.
_ENTRY_VOLUME = r"(?:~\s*|about\s+)?\d+(?:[.,]\d+)?\s*(?:[µμu]l|ml|nl)\b"
# a lead may open with the unit it is set up for ("For each reaction, combine the following:")
_COMPONENT_LEAD = re.compile(r"^(?:(?:for|per)\s+(?:each|every|one|a|1)\s+(?:reaction|sample|well|tube|rxn|assay|library)s?\s*,?\s+)?"
                             r"(?:\w+ly\s+)?(?P<verb>add|combine|mix|assemble|pipette|pipet|dispense|set up)\b(?P<body>[^:]*):\s*(?P<rest>.*)$", re.I)
# what a lead may say besides its destination: the list it announces, the order, where and how it is set up
_LEAD_WORDS = re.compile(r"\((?:[^()]|\([^()]*\))*\)|\b(?:(?:the\s+)?following(?:\s+(?:reagents?|components?|solutions?|ingredients|volumes?|amounts?))?"
                         r"|(?:in|into)\s+(?:the\s+following|this|that)\s+order|together|on\s+ice|at\s+room\s+temperature|at\s+RT"
                         r"|(?:for|per)\s+(?:each|one|every|a|1)?\s*(?:reaction|sample|well|tube|rxn|assay)s?"
                         r"|(?:the|a|an|each|one|your)\s+(?:[\w-]+\s+){0,2}?(?:reactions?|rxns?|(?:master\s+|pre)?mix(?:ture)?|digest(?:ion)?|"
                         r"ligation|assay|cocktail)\b(?!\s+(?:tubes?|plates?))"
                         r"|in\s+order|as\s+follows|reagents?|components?)\b", re.I)
_DESTINATION = re.compile(r"^(?:in|into|to)\s+\S", re.I)
# a name may open with a strength ("10x buffer", "70% ethanol", "3 M sodium acetate")
# or with a number glued to it ("5' phosphorylated oligo", "2-mercaptoethanol", "6-FAM primer")
_NAME_START = r"(?:[^\d\s]|\d+(?:\.\d+)?\s*(?:[x×]|%|m?M\b)|\d+(?:['′]|-(?=[A-Za-z])))"
_AMOUNT_FIRST = re.compile(r"^(?P<amt>" + _ENTRY_VOLUME + r")\s+(?:of\s+)?(?P<name>" + _NAME_START + r".*?)$", re.I)
_NAME_FIRST = re.compile(r"^(?P<name>[^\d\W].*?)\s*[:,=–-]?\s+(?P<amt>" + _ENTRY_VOLUME + r")$", re.I)
# "X from the 'Annealing' section above", "Y (from step 4)": where the liquid was made, no part of its name
_SECTION_REFERENCE = re.compile(r"\s+\(?(?:from|see|as (?:in|made in|prepared in))\s+(?:[^()]*?)\b(?:section|step|above|below)\b.*$", re.I)
_BRACKETED = re.compile(r"\((?:[^()]|\([^()]*\))*\)")
_TRAILING_ASIDE = re.compile(r"\s*\((?:[^()]|\([^()]*\))*\)\s*$")


def _component_lead(text: str) -> tuple[str, str] | None:
    """(destination phrase or "", text after the colon) when `text` announces a list of components."""
    m = _COMPONENT_LEAD.match(text.strip())
    # a total in brackets ("(20 µL in all)") is the lead's aside; an amount outside is an addition of its own
    if not m or re.search(_ENTRY_VOLUME, _BRACKETED.sub(" ", m.group("body")), re.I):
        return None
    rest = _LEAD_WORDS.sub(" ", m.group("body"))
    rest = re.sub(r"\s+", " ", rest).strip(" ,")
    if rest and not _DESTINATION.match(rest):
        return None
    if re.search(r"\bor\b", rest, re.I):
        rest = ""  # "in a tube or plate": the text leaves the vessel open, so none is named
    # an addition goes "into" its vessel ("add 2 µL of X in the tube" reads as where X already is)
    return re.sub(r"^in\b", "into", rest, flags=re.I), m.group("rest").strip()


def _component_entry(text: str) -> tuple[str, str] | None:
    """(amount, name) of one list entry, or None when the text is anything else (an instruction, a
    recipe line of concentrations, an entry stating two amounts)."""
    t = text.strip(" ;,.")
    amount_first = _AMOUNT_FIRST.match(t)
    m = amount_first or _NAME_FIRST.match(t)
    if not m:
        return None
    name = _TRAILING_ASIDE.sub("", _SECTION_REFERENCE.sub("", m.group("name"))).strip(" ;,.:")
    first = name.split()[0].lower() if name.split() else ""
    # a verb opening the name-first form is an instruction ("Add 5 µl"); after an amount it names ("6 µl insert")
    if (not re.search(r"[A-Za-z]{2,}", name) or re.search(_ENTRY_VOLUME, name, re.I) or (is_known_verb(first) and not amount_first)
            or first in ("to", "into", "in", "for", "at", "with", "and", "then", "total", "final")):
        return None
    return m.group("amt"), name


def expand_component_lists(clauses: list[Clause]) -> list[Clause]:
    """Each entry of a component list becomes an addition into the lead's destination; its source is
    the entry's sentence and the lead's. A lead whose entries the text does not hold (a table left out)
    is withheld: nothing is added of "the following"."""
    out: list[Clause] = []
    i = 0
    while i < len(clauses):
        lead = _component_lead(clauses[i].text)
        if lead is None:
            out.append(clauses[i])
            i += 1
            continue
        destination, rest = lead
        candidates = ([replace(clauses[i], text=rest)] if rest else []) + list(clauses[i + 1:])
        entries = []
        for c in candidates:
            entry = _component_entry(c.text)
            if entry is None:
                break
            entries.append((c, entry))
        if not entries:
            if rest:
                out.append(clauses[i])
            else:
                out.append(replace(clauses[i], withheld="the components to add are not listed in the text (a table or list "
                                                         "it refers to is missing)"))
            i += 1
            continue
        lead_source = clauses[i].source
        for c, (amount, name) in entries:
            # the entry's own sentence first: its name and amount are looked up there before the lead's
            source = tuple(c.source) + tuple(x for x in lead_source if x not in c.source)
            out.append(make_clause(c.step, f"add {amount} of {name} {destination}".strip(), c.condition, source))
        i += 1 + len(entries) - (1 if rest else 0)
    return out
