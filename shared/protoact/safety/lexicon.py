"""Cue lexicons of the safety checker: one small data table per role, no sentence patterns.

Every entry is a lemma (or a lemma sequence for a phrase). `protoact.safety.reading` reduces each
word of a sentence to its lemma (inflections, British -ise/-isation spellings, pipet/pipette) and
finds these entries; `protoact.safety.review` decides from what it found. To teach the checker a new
word, add it to the right table here: no code changes.

The verb tables were checked against the Action entities of WLP `train` (the verbs whose Acts-on
argument is a supernatant, a flow-through, a medium or wash, a pellet, cells, an eluate...): see
`benchmarks/bench_safety.py --lexicon`, which prints the train verbs of each kind that the tables
do not know yet. WLP `dev` is used only to measure.
"""

from __future__ import annotations

# --- verbs ---------------------------------------------------------------------------------------

# send a liquid (or whatever the object is) to waste, whatever the object
DISCARD_VERBS = frozenset({
    "discard", "dispose", "waste", "drain", "dump", "trash", "eliminate",
    ("throw", "away"), ("throw", "out"), ("pour", "away"),
    ("wipe", "away"), ("drain", "away"), ("dump", "out"), ("flick", "off"),
})
# take something out of its container: waste or keep depending on the object and what follows
# ("pour off the supernatant" discards it; "pour off the supernatant into a fresh tube" keeps it)
TAKE_VERBS = frozenset({
    "aspirate", "remove", "removal", "withdraw", "draw", "suck", "take", "siphon", "decant",
    ("take", "up"), ("take", "off"), ("draw", "up"), ("take", "out"), ("pull", "off"), ("pull", "out"),
    ("pour", "off"), ("pour", "out"), ("pipette", "off"), ("pipette", "out"), ("draw", "off"),
    ("suck", "off"), ("suck", "out"), ("tip", "off"),
})
# take verbs that empty what they are used on even with no object named ("aspirate", "pour off")
TAKE_EMPTIES = frozenset({"aspirate", "suck", "siphon", "decant", ("pour", "off"), ("pour", "out"), ("pipette", "off"),
                          ("pipette", "out"), ("draw", "off"), ("suck", "off"), ("suck", "out"), ("tip", "off")})
# keep something (or move it somewhere it is kept)
KEEP_VERBS = frozenset({
    "keep", "save", "retain", "collect", "recover", "harvest", "pool", "store", "preserve", "reserve",
    "transfer", "move", "combine", "aliquot", "elute", "isolate", "gather", "leave",
    ("set", "aside"), ("hold", "on"),
})
# words after a TAKE verb that send the liquid to waste
TO_WASTE = frozenset({"waste", "aspirator", ("waste", "container"), ("waste", "bottle"), "sink", "bleach"})
# verbs that, after a TAKE verb in the same sentence, show that what was taken is put somewhere
DELIVER_VERBS = frozenset({
    "transfer", "move", "add", "dispense", "expel", "release", "place", "put", "seed", "plate",
    "deposit", "load", "layer", "pour", "combine", "pool", "aliquot", "distribute", "inoculate",
})
# deliver verbs that bring something new rather than what was just taken up ("remove the medium and
# add fresh medium": the medium added is not the one removed)
NEW_MATERIAL_VERBS = frozenset({"add", "layer", "inoculate", "fill", "top"})
# containers that hold what is taken to keep it ("into a tip", "into a new tube")
KEEP_CONTAINERS = frozenset({
    "tip", "pipette", "tube", "flask", "well", "plate", "dish", "vial", "cryovial", "bottle",
    "column", "cuvette", "slide", "microtube", "eppendorf", "falcon", "conical",
})
# solid things a discard verb may act on: discarding one of them is not discarding a liquid
SOLIDS = KEEP_CONTAINERS | frozenset({"column", "filter", "syringe", "membrane", "gel", "strainer", "glove",
                                      "cap", "lid", "needle", "cartridge", "mesh", "insert", "coverslip",
                                      "coverglass", "parafilm", "foil", "paper", "towel", "blade", "scalpel"})
# verbs whose product is a liquid that is kept even when the sentence does not name it ("elute")
PRODUCT_VERBS = {"elute": "eluate"}
# adjectives that mark a fresh destination container ("a new tube")
FRESH = frozenset({"new", "fresh", "clean", "empty", "second", "third", "another", "sterile", "labeled",
                   "separate", "receiving", "collection"})

# putting into / taking out of a device
PLACE_VERBS = frozenset({
    "put", "place", "return", "insert", "load", "set", "transfer", "move", "position", "seat", "slot",
    "leave", "keep", "store", "incubate", "mount", "stand", ("put", "back"),
})
REMOVE_VERBS = frozenset({
    "remove", "removal", "take", "withdraw", "retrieve", "lift", "unload", "pull", "get", "extract",
    ("take", "out"), ("pull", "out"), ("lift", "out"), ("bring", "out"),
})
# placing verbs after which the object stays in the device (so a take-out contradicts the sentence)
STAY_VERBS = frozenset({"return", "leave", "keep", "store", ("put", "back"), "stand"})
# verbs after which a new supernatant forms: a liquid kept before them is not the one discarded after
SPIN_VERBS = frozenset({"centrifuge", "spin", "centrifugation", ("spin", "down")})
# a verb that runs the device (its take-out is implied once the run is over)
RUN_VERBS = frozenset({"centrifuge", "spin", "incubate", "run", "start", "culture", "grow", "heat",
                       "chill", "cool", "freeze", "shake", "rotate", "wait", "leave", "thaw", "warm",
                       "equilibrate", "dry", "hold", "sit"})

# --- nouns ---------------------------------------------------------------------------------------

# what is usually discarded: the liquid above a pellet or left in a vessel
WASTE_LIQUIDS = frozenset({
    "supernatant", "supernate", "medium", "media", ("culture", "medium"), ("spent", "medium"),
    ("old", "medium"), ("growth", "medium"), "flowthrough", ("flow", "through"), "wash",
    ("wash", "buffer"), ("wash", "solution"), ("washing", "solution"), ("washing", "buffer"), "liquid",
    "fluid", "trypsin", "pbs", "dpbs", "hbss", "ethanol", "isopropanol", "buffer", "solution",
    "residue", "excess", ("residual", "liquid"), "xylene", "phenol", "chloroform", ("dead", "cell"), ("floating", "cell"),
    ("unattached", "cell"), ("nonadherent", "cell"), ("non", "adherent", "cell"), "debris", "lipid",
    ("upper", "layer"), ("fat", "layer"), "methanol", "fixative", "blocking", "stain",
})
# what is usually the sample: discarding it destroys the work
SAMPLES = frozenset({
    "cell", "pellet", ("cell", "pellet"), "suspension", ("cell", "suspension"), "eluate", "elution",
    "dna", "rna", "cdna", "plasmid", "protein", "lysate", "filtrate", "sample", "tissue", "organoid",
    "colony", "interphase", "interface", ("buffy", "coat"), "virus",
    "bead", "precipitate", "spheroid", "embryo", "library", "homogenate", "eluant", "blood", "culture",
})
# among SAMPLES, the liquids: keeping them is what a discard of the liquid contradicts
SAMPLE_LIQUIDS = frozenset({"eluate", "elution", "lysate", "filtrate", "suspension", ("cell", "suspension"),
                            "dna", "rna", "cdna", "plasmid", "virus", "library", "homogenate", "eluant"})
# among them, those that are the product of a step: naming one is enough to make a discard suspicious
PRODUCT_LIQUIDS = frozenset({"eluate", "elution", "eluant", "lysate", "filtrate", "dna", "rna", "cdna", "plasmid",
                             "virus", "library", "homogenate"})
# a sample word that follows one of these is what is thrown away ("the contaminating DNA")
WASTE_MODIFIERS = frozenset({"contaminating", "residual", "excess", "unbound", "dead", "floating", "unused",
                             "old", "spent", "used", "unattached", "nonadherent", "leftover", "unwanted",
                             "extra", "waste", "excessive", "surplus"})
# a sample word followed by one of these names equipment or a property, not the sample ("cell strainer")
NOT_SAMPLE_AFTER = frozenset({"strainer", "scraper", "counter", "holder", "hood", "line", "bank", "count",
                              "number", "density", "viability", "type", "cabinet", "lifter", "sorter",
                              "concentration", "quality", "yield", "size", "stock", "kit", "ladder", "marker"})
# phrases that contain a sample word but are not a sample
NOT_THINGS = frozenset({("flow", "cell"), ("cell", "culture", "hood"), ("sample", "buffer"),
                        ("loading", "buffer")})
# liquids a sample may be in, neutral between keeping and discarding
NEUTRAL_LIQUIDS = frozenset({("aqueous", "phase"), ("organic", "phase"), "phase", "layer", ("upper", "phase"),
                             ("lower", "phase"), "fraction"})

# the liquids each discard primitive sends to waste (used to name what the sentence keeps)
DISCARDS = {
    "discard_supernatant": "the supernatant",
    "discard_medium": "the medium",
}

# devices: the lemma sets that name the device of each put-into / take-out primitive
DEVICES = {
    "incubator": frozenset({"incubator", ("co2", "incubator"), "incubate"}),
    "centrifuge": frozenset({"centrifuge", "microcentrifuge", "microfuge", "rotor", "centrifugation"}),
}
PUT_INTO = {"put_into_incubator": "incubator", "put_into_centrifuge": "centrifuge", "put_into_device": None}
TAKE_OUT = {"take_out_incubator": "incubator", "take_out_centrifuge": "centrifuge", "take_out_device": None}

# --- prepositions --------------------------------------------------------------------------------

SOURCE_PREPS = frozenset({"from", ("out", "of"), ("off", "of")})
# destination prepositions of a transfer; "in" and "on" are too loose there ("cells in PBS")
TARGET_PREPS = frozenset({"into", "to", "onto", "inside", ("back", "into"), ("back", "to")})
# where something is put in a device, "in" counts too ("place the plate in the incubator")
DEVICE_PREPS = TARGET_PREPS | {"in", "within", ("back", "in")}
# words after which a verb's object is no longer sought ("transfer the filters to PBS": not PBS)
OBJECT_STOP = frozenset({"from", "into", "to", "onto", "in", "on", "with", "for", "at", "by", "using", "through",
                         "via", "until", "before", "after", "inside", "under", "over", "while", "if",
                         "when", "unless", "as"})
# words that end a prepositional phrase
PHRASE_STOP = frozenset({"and", "or", "then", "with", "for", "at", "until", "by", "using", "while", "before",
                         "after", "but", "so", "which", "that", "containing", "without", "under", "through",
                         "via", "per", "as", "if", "when", "leaving", "taking", "avoiding"})
# words that carry no meaning when comparing a phrase with a parameter value
FUNCTION_WORDS = frozenset({"the", "a", "an", "of", "this", "that", "these", "those", "it", "them", "its",
                            "each", "all", "your", "one", "some", "any", "containing", "with", "previously",
                            "s", "c", "same"})

# --- negation, options, conditions ---------------------------------------------------------------

NEGATION = frozenset({"not", "never", "no", "without", "avoid", "nor", "dont", ("do", "not"), ("don", "t"),
                      ("rather", "than"), ("instead", "of"), ("careful", "not"), ("refrain", "from")})
# how many words after a negation cue it reaches (stops at a clause boundary)
NEGATION_SCOPE = 4
OPTION = frozenset({"optionally", "optional", "alternatively", "alternative", ("if", "desired"),
                    ("if", "preferred"), ("if", "wished"), ("if", "you", "wish"), ("you", "may"),
                    ("you", "can"), ("can", "also"), ("or", "instead"), ("may", "also")})
CONDITION = frozenset({"if", "unless", "whether", ("in", "case"), ("provided", "that"), ("only", "when"),
                       "otherwise", ("depending", "on")})
# words that close a clause (negation scope and prepositional phrases stop there)
CLAUSE_BREAK = frozenset({";", ".", ":", "!", "?", "then", "but", "and", "while", "whereas", "("})

# --- which verbs trigger which primitive (for negation) ------------------------------------------

TRIGGERS = {
    "discard_supernatant": DISCARD_VERBS | TAKE_VERBS,
    "discard_medium": DISCARD_VERBS | TAKE_VERBS | {"change", "replace", "exchange", "wash", "rinse"},
    "aspirate": TAKE_VERBS,
    "dispense": DELIVER_VERBS,
    "transfer_liquid": DELIVER_VERBS | TAKE_VERBS,
    "transfer": DELIVER_VERBS | REMOVE_VERBS,
    "pick_and_place": PLACE_VERBS | DELIVER_VERBS,
    "put_into_incubator": PLACE_VERBS | {"incubate"},
    "take_out_incubator": REMOVE_VERBS,
    "put_into_centrifuge": PLACE_VERBS | {"centrifuge", "spin"},
    "take_out_centrifuge": REMOVE_VERBS,
    "set_centrifuge": frozenset({"centrifuge", "spin", "set"}),
    "start_device": frozenset({"start", "run", "centrifuge", "spin", "switch", "turn"}),
    "put_into_device": PLACE_VERBS,
    "take_out_device": REMOVE_VERBS,
    "set_incubator": frozenset({"incubate", "set", "culture"}),
    "resuspension": frozenset({"resuspend", "suspend", "mix", "pipette"}),
    "shake": frozenset({"shake", "swirl", "rock", "agitate", "tap", "flick", "invert", "mix"}),
    "cell_seed": frozenset({"seed", "plate", "add", "dispense", "transfer"}),
    "cell_dilution": frozenset({"dilute", "adjust"}),
    "cell_storage": frozenset({"aliquot", "freeze", "store", "dispense", "distribute", "split"}),
    "add_reagent_to_plate": frozenset({"add", "dispense", "pipette"}),
    "filter_cell_suspension": frozenset({"filter", "strain", "pass"}),
    "cut_in_piece": frozenset({"cut", "mince", "chop", "dice"}),
    "count_cells_trypan_blue": frozenset({"count"}),
    "microscopic_observe": frozenset({"observe", "check", "examine", "inspect", "look"}),
    "measure_cell_viability": frozenset({"measure", "read"}),
}

# parameter pairs whose direction (source -> destination) the sentence must agree with
DIRECTIONS = {
    "transfer": ("source", "target"),
    "transfer_liquid": ("source", "target"),
    "cell_seed": ("source", "plate"),
    "filter_cell_suspension": ("source", "target"),
    "cell_storage": ("source", "container"),
}
# single-destination parameters: the sentence must not name them as a source
DESTINATIONS = {
    "dispense": "place",
    "pick_and_place": "place",
    "add_reagent_to_plate": "plate",
}
# primitives that destroy what they act on; conditions in the sentence make them unsafe
DESTRUCTIVE = frozenset({"discard_supernatant", "discard_medium"})

# irregular forms -> lemma (regular -ed/-ing/-s forms are reduced by rule)
IRREGULAR = {
    "took": "take", "taken": "take", "kept": "keep", "spun": "spin", "threw": "throw", "thrown": "throw",
    "drew": "draw", "drawn": "draw", "left": "leave", "put": "put", "set": "set", "got": "get",
    "gotten": "get", "brought": "bring", "held": "hold", "pipet": "pipette", "pipets": "pipette",
    "pipetted": "pipette", "pipetting": "pipette", "pipeted": "pipette", "pipeting": "pipette",
    "pipettes": "pipette", "media": "media", "cells": "cell", "don't": "dont", "shouldn't": "not",
    "mustn't": "not", "isn't": "not", "can't": "not", "cannot": "not", "supernatants": "supernatant",
    "flow-through": "flowthrough", "co₂": "co2", "centrifuged": "centrifuge", "centrifuging": "centrifuge",
    "incubated": "incubate", "incubating": "incubate", "better": "better",
}

# a liquid followed by one of these and a sample ("the medium containing the cells") is the sample
CARRIES = frozenset({"contain", "with", "hold", "carry", "bearing"})
