# Reviewer notes written for this test set (not taken from BioP2E), on the project's own examples/
# and on passages of the WLP development split (read from ../shared at run time: `wlp` names the
# file and the lines used, numbered as in the file with the title as line 0; the passage is given
# to the parser as "N. <line N>", so "step N" is line N).
#
# Each case: the note, the outcome it must get, and the expected revised parse as its difference
# from Y0 in program actions (`added` / `removed`: every action that appears in one and not the
# other, matched by the keys given; `monitors_added` likewise for monitor items). For
# already_satisfied and not_applied the revised parse must equal Y0.
#
# Y0 is what the rules parser gives today; if the parser changes so that a case's premise no longer
# holds (the parse already does what an "applied" note asks), the case is updated, not the engine.

cases:
  # --- examples/hek293-passage-trypsin ------------------------------------------------------
  - id: hek-rinse-cycle-polite
    protocol: examples/hek293-passage-trypsin
    note: Could you make sure the PBS rinse in step 1 is written once (add PBS, swirl the flask, take the PBS off into the waste) and then repeated, for two rinses in all?
    outcome: already_satisfied

  - id: hek-loosen-pellet-imperative
    protocol: examples/hek293-passage-trypsin
    note: "Step 4: right after the supernatant is removed, shake the 15 mL centrifuge tube gently to loosen the pellet, before the fresh medium goes in."
    outcome: applied
    added: [{action: shake, object: 15 mL centrifuge tube}]

  - id: hek-speed-contradicts-protocol
    protocol: examples/hek293-passage-trypsin
    note: Centrifuge at 300 x g instead of 200 x g in step 3.
    outcome: not_applied
    reason: contradicts the protocol

  - id: hek-step-that-does-not-exist
    protocol: examples/hek293-passage-trypsin
    note: In step 7 the flask has to be checked under the microscope.
    outcome: not_applied
    reason: no step 7

  - id: hek-delete-subtask-by-number
    protocol: examples/hek293-passage-trypsin
    note: Subtask 8 (a shake right after the trypsin goes in) is not asked for by the protocol; please delete it.
    outcome: applied
    removed: [{action: shake}]

  - id: hek-quoted-step-three-subtasks
    protocol: examples/hek293-passage-trypsin
    note: '"Return the new flask to the incubator" covers three subtasks: placing the flask inside, setting 37 °C and 5% CO2, and starting the incubator.'
    outcome: already_satisfied

  - id: hek-empty-note
    protocol: examples/hek293-passage-trypsin
    note: "   "
    outcome: not_applied
    reason: empty

  # --- examples/jurkat-suspension-passage ---------------------------------------------------
  - id: jurkat-swirl-before-collecting
    protocol: examples/jurkat-suspension-passage
    note: Swirl the T75 flask gently before the cell suspension is collected into the 50 mL tube.
    outcome: applied
    added: [{action: shake, object: T75 flask}]

  - id: jurkat-stand-before-incubator
    protocol: examples/jurkat-suspension-passage
    note: After seeding, let the flasks stand for 10 min before they go into the incubator.
    outcome: applied
    monitors_added: [{type: wait_time, time: 10min}]

  - id: jurkat-partly-unsupported
    protocol: examples/jurkat-suspension-passage
    note: After the 48 h culture, add 5 mL of fresh RPMI 1640 supplemented with 10% FBS to the flasks and count the cells with a flow cytometer.
    outcome: partially_applied
    added: [{action: aspirate, amount: 5mL}, {action: dispense, amount: 5mL}]
    reason: flow cytometer

  - id: jurkat-discard-once-spun
    protocol: examples/jurkat-suspension-passage
    note: The supernatant ought to be discarded once the spin is over.
    outcome: already_satisfied

  - id: jurkat-not-a-lab-operation
    protocol: examples/jurkat-suspension-passage
    note: Sing to the cells while they grow.
    outcome: not_applied

  # --- examples/thawing-frozen-cells --------------------------------------------------------
  - id: thaw-check-before-incubator
    protocol: examples/thawing-frozen-cells
    note: After the medium change on the next day, check the cells in the T75 flask under the microscope before the flask is put back into the incubator.
    outcome: applied
    added: [{action: transfer, target: microscopic observation area}, {action: microscopic_observe, object: T75 flask}]

  - id: thaw-other-language
    protocol: examples/thawing-frozen-cells
    note: Nach dem Zentrifugieren muss der Überstand verworfen werden und die Zellen werden in frischem Medium aufgenommen.
    outcome: not_applied
    reason: not in English

  - id: thaw-spread-by-rocking
    protocol: examples/thawing-frozen-cells
    note: The flask is rocked to spread the cells before it goes into the incubator, and the incubator is then set and started.
    outcome: already_satisfied

  # --- examples/tissue-digestion-filtration -------------------------------------------------
  - id: tissue-rinse-volume
    protocol: examples/tissue-digestion-filtration
    note: The strainer rinse should use 1 mL of PBS.
    outcome: applied
    removed: [{action: aspirate, object: PBS, amount: 2mL}, {action: dispense, amount: 2mL}]
    added: [{action: aspirate, object: PBS, amount: 1mL}, {action: dispense, amount: 1mL}]

  - id: tissue-collagenase-from-ratio
    protocol: examples/tissue-digestion-filtration
    note: The collagenase goes in at 1 mL per 0.2 g, for about 1 g of kidney tissue.
    outcome: already_satisfied

  - id: tissue-first-spin-discard
    protocol: examples/tissue-digestion-filtration
    note: After the first centrifugation the supernatant must be poured off.
    outcome: already_satisfied

  - id: tissue-no-resuspension-contradicts
    protocol: examples/tissue-digestion-filtration
    note: Do not resuspend the cells in the PBS during the washes.
    outcome: not_applied
    reason: contradicts the protocol

  - id: tissue-wash-cycle-defined
    protocol: examples/tissue-digestion-filtration
    note: "Each PBS wash should consist of: add 5 mL of PBS, resuspend the cells, centrifuge at 300 x g for 5 min, then remove the supernatant; two washes in total."
    outcome: already_satisfied

  # --- examples/cck8-viability-assay --------------------------------------------------------
  - id: cck8-shake-after-drug
    protocol: examples/cck8-viability-assay
    note: After the drug dilution is added to the wells, shake the 96-well plate gently.
    outcome: applied
    added: [{action: shake, object: 96-well plate}]

  - id: cck8-keep-microscope-check
    protocol: examples/cck8-viability-assay
    note: Subtasks 17-19 (the microscope check after the overnight incubation) are right.
    outcome: already_satisfied

  - id: cck8-wavelength-stated
    protocol: examples/cck8-viability-assay
    note: Read the plate at 450 nm.
    outcome: already_satisfied

  - id: cck8-wavelength-contradicts
    protocol: examples/cck8-viability-assay
    note: The absorbance should be read at 490 nm.
    outcome: not_applied
    reason: contradicts the protocol

  - id: cck8-remove-medium-before-drug
    protocol: examples/cck8-viability-assay
    note: The old medium has to come off the wells before the drug dilution is added.
    outcome: already_satisfied

  # --- WLP passages -------------------------------------------------------------------------
  # the parser reads "remove and discard" as one removal, so the parse already has the single discard
  - id: wlp202-single-discard
    wlp: {file: protocol_202, lines: [4, 8]}
    note: In step 7 only the supernatant is thrown away; there is no separate removal of culture medium.
    outcome: already_satisfied

  - id: wlp202-resuspend-volume
    wlp: {file: protocol_202, lines: [4, 8]}
    note: In step 8 the cells are resuspended in 2 mL of RPMI with 10% FCS.
    outcome: already_satisfied

  - id: wlp1-medium-before-resuspension
    wlp: {file: protocol_1, lines: [1, 6]}
    note: After the spin in step 3, add 50 uL of fresh growing medium before the cells are resuspended.
    outcome: applied
    added: [{action: aspirate, amount: 50μL}, {action: dispense, amount: 50μL}]

  - id: wlp250-no-strainer-rinse
    wlp: {file: protocol_250, lines: [1, 2]}
    note: Step 2 says nothing about rinsing the filter; the rinse with PBS must not be there.
    outcome: applied
    removed: [{action: aspirate, object: PBS}, {action: dispense, place: the inner surface of 70μm filter}]

  - id: wlp287-count-is-there
    wlp: {file: protocol_287, lines: [4, 6]}
    note: A trypan blue count must come before the concentration is adjusted.
    outcome: already_satisfied

  - id: wlp287-buffer-volume
    wlp: {file: protocol_287, lines: [4, 6]}
    note: "Step 4: resuspend in 1 mL of MojoSort buffer."
    outcome: applied
    removed: [{action: aspirate, amount: 2mL}, {action: dispense, amount: 2mL}]
    added: [{action: aspirate, amount: 1mL}, {action: dispense, amount: 1mL}]

  - id: wlp28-partial-supernatant
    wlp: {file: protocol_28, lines: [9, 12]}
    note: In step 11 only 800 µl of the supernatant is taken off; the rest stays with the pellet.
    outcome: not_applied
    reason: 800

  - id: wlp28-second-spin-missing
    wlp: {file: protocol_28, lines: [9, 12]}
    note: After the second centrifugation the supernatant has to be discarded.
    outcome: not_applied
    reason: only 1

  - id: wlp28-observe-after-spin
    wlp: {file: protocol_28, lines: [9, 12]}
    note: please add a look under the microscope after the pellet is resuspended
    outcome: applied
    added: [{action: transfer, target: microscopic observation area}, {action: microscopic_observe}]
