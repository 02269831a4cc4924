# The ProtoAct action space: the single source of truth for monitor types, action primitives,
# their parameters and constraints. Pydantic models, validation and the exported JSON Schema
# (schemas/action_program.schema.json) are all derived from this file; to add a primitive, add an
# entry here and regenerate the JSON Schema with `protoact schema --write`.
version: 1

# Value kinds. `pattern` is what a measured value must look like when it starts with a number;
# `symbolic: true` also admits a symbolic amount that starts with a letter ("V mL",
# "appropriate volume"), because annotators write those when the protocol computes the value;
# `symbols: [...]` admits only the symbolic values listed (those the text itself states: "room temperature").
value_kinds:
  text:
    description: Free text naming an object, a place, a reagent or a condition.
  volume:
    description: A liquid volume with its unit, written without a space (2mL, 500μL), a range the text states (1-2mL), or a multiple of the liquid already there as the text states it (2 volumes, 1/10 volume).
    units: [mL, μL, µL, L, nL]
    pattern: '^(?:[0-9]+(?:\.[0-9]+)?(?:-[0-9]+(?:\.[0-9]+)?)?\s?(?:mL|μL|µL|L|nL)|[0-9]+(?:\.[0-9]+)?(?:/[0-9]+)?\s(?:volumes?|vol))$'
    symbolic: true
  force:
    description: Relative centrifugal force in multiples of g (650g), or a range the text states (300-400g).
    units: [g]
    pattern: '^[0-9]+(?:\.[0-9]+)?(?:-[0-9]+(?:\.[0-9]+)?)?\s?(?:×\s?)?g$'
  speed:
    description: Rotational speed (1000r/min), a range the text states (1200-1500r/min), or a symbolic speed the text states (maximum speed).
    units: [r/min, rpm]
    pattern: '^[0-9]+(?:\.[0-9]+)?(?:-[0-9]+(?:\.[0-9]+)?)?\s?(?:r/min|rpm)$'
    symbols: [maximum speed]
  duration:
    description: A duration (30s, 10min, 24h, 2d).
    units: [s, min, h, d]
    pattern: '^[0-9]+(?:\.[0-9]+)?(?:-[0-9]+(?:\.[0-9]+)?)?\s?(?:s|sec|min|h|d)$'
    symbolic: true
  temperature:
    description: A temperature in degrees Celsius (37℃, -80℃), a range the text states (55-60℃), or a symbolic temperature the text states (room temperature, on ice).
    units: [℃, °C]
    pattern: '^-?[0-9]+(?:\.[0-9]+)?(?:--?[0-9]+(?:\.[0-9]+)?)?\s?(?:℃|°C)$'
    symbols: [room temperature, on ice]
  percentage:
    description: A concentration in percent (5%).
    units: ['%']
    pattern: '^[0-9]+(?:\.[0-9]+)?\s?%$'
  density:
    description: A cell density (1×10^6 cell/mL).
    units: [cell/mL, cells/mL]
    pattern: '^[0-9]+(?:\.[0-9]+)?\s?(?:(?:×|x|\*)\s?10\^?[0-9]+)?\s?cells?/mL$'
    symbolic: true
  wavelength:
    description: A light wavelength (450nm).
    units: [nm]
    pattern: '^[0-9]+(?:\.[0-9]+)?\s?nm$'
  size:
    description: A piece size or volume (1mm³).
    units: [mm³, mm]
    pattern: '^[0-9]+(?:\.[0-9]+)?\s?(?:mm³|mm3|mm)$'
    symbolic: true
  count:
    description: A whole number of extra repetitions, as an integer or a digit string.
    integer: true
    minimum: 1
  action_name:
    description: The name of an action primitive in this file.
    enum_of: actions

monitors:
  device_state:
    description: A device must be in (or be seen in) a given state before the block starts.
    parameters:
      device: {kind: text, required: true, description: The device whose state is checked.}
      state: {kind: text, required: true, description: The state it must be in.}
  wait_time:
    description: A waiting period must have elapsed before the block starts; waiting is never an action.
    parameters:
      time: {kind: duration, required: true, description: How long to wait.}
      device: {kind: text, required: false, description: The device that is running while we wait.}
      temp: {kind: temperature, required: false, description: The temperature the text states for the wait (room temperature, on ice, 4℃).}
  visual_state:
    description: Something visible (a colour, clarity, confluence, a completed step) must be confirmed.
    parameters:
      observe: {kind: text, required: true, description: What must be seen.}
  resource_ready:
    description: The containers, devices, instruments and solutions the block uses must be at hand.
    parameters:
      prepare: {kind: text, required: true, description: Comma-separated list of what must be ready.}

actions:
  # --- general ---
  pick_and_place:
    category: general
    description: Grip a solid object and set it down at a destination.
    parameters:
      object: {kind: text, required: true, description: What is gripped.}
      place: {kind: text, required: true, description: Where it is set down.}
  transfer:
    category: general
    description: Move a non-liquid item (tissue, a container) from one place to another.
    parameters:
      object: {kind: text, required: true, description: What is moved.}
      source: {kind: text, required: true, description: Where it comes from.}
      target: {kind: text, required: true, description: Where it goes.}
  repeat:
    category: general
    description: Replay the actions from an earlier action up to here.
    parameters:
      back: {kind: action_name, required: true, description: The most recent earlier action the replay jumps back to.}
      count: {kind: count, required: true, description: Extra repetitions beyond the first pass (three washes in total give 2).}
  shake:
    category: general
    description: Agitate or gently swirl a container.
    parameters:
      object: {kind: text, required: true, description: The container that is swirled.}
      time: {kind: duration, required: false, description: How long, when the text states it.}
      speed: {kind: speed, required: false, description: The shaking or vortexing speed, when the text states it.}
  # --- liquid handling ---
  aspirate:
    category: liquid_handling
    description: Draw a liquid into the pipette.
    parameters:
      object: {kind: text, required: true, description: The liquid drawn up.}
      amount: {kind: volume, required: true, description: How much.}
  dispense:
    category: liquid_handling
    description: Expel the liquid held in the pipette into a receiving container.
    parameters:
      place: {kind: text, required: true, description: The receiving container.}
      amount: {kind: volume, required: true, description: How much.}
  transfer_liquid:
    category: liquid_handling
    description: Move a liquid between two containers with the pipette in one operation.
    parameters:
      source: {kind: text, required: true, description: The container it is drawn from.}
      target: {kind: text, required: true, description: The container it is expelled into.}
      volume: {kind: volume, required: false, description: How much is moved, when the text states it.}
  discard_supernatant:
    category: liquid_handling
    description: Remove the supernatant above a pellet and send it to waste.
    parameters:
      object: {kind: text, required: true, description: The container holding the supernatant.}
      volume: {kind: volume, required: false, description: How much is removed, when the text states a part ("remove 40 µL of the supernatant"); absent, all of it.}
  discard_medium:
    category: liquid_handling
    description: Remove the culture medium or wash liquid from a culture vessel and send it to waste.
    parameters:
      object: {kind: text, required: true, description: The vessel emptied.}
      volume: {kind: volume, required: false, description: How much is removed, when the text states a part; absent, all of it.}
  # --- devices ---
  put_into_centrifuge:
    category: device
    description: Seat a centrifuge tube in a rotor position.
    parameters:
      object: {kind: text, required: true, description: The tube.}
  take_out_centrifuge:
    category: device
    description: Lift a tube out of the centrifuge and secure it on the bench.
    parameters:
      object: {kind: text, required: true, description: The tube.}
  set_centrifuge:
    category: device
    description: Program the centrifuge run.
    parameters:
      force: {kind: force, required: false, description: Relative centrifugal force.}
      speed: {kind: speed, required: false, description: Rotor speed.}
      time: {kind: duration, required: true, description: Run time.}
      temp: {kind: temperature, required: false, description: Rotor temperature, when the text states it.}
    constraints:
      - {rule: exactly_one_of, fields: [force, speed], message: set_centrifuge takes a force or a speed, not both and not neither}
  put_into_incubator:
    category: device
    description: Place a culture vessel inside the incubator.
    parameters:
      object: {kind: text, required: true, description: The vessel.}
  take_out_incubator:
    category: device
    description: Take a culture vessel out of the incubator and set it down on the bench.
    parameters:
      object: {kind: text, required: true, description: The vessel.}
  set_incubator:
    category: device
    description: Program the incubator atmosphere and temperature, which starts incubation.
    parameters:
      CO2: {kind: percentage, required: true, description: CO2 concentration.}
      temp: {kind: temperature, required: true, description: Temperature.}
  start_device:
    category: device
    description: Switch a device on or start its programmed run.
    parameters:
      device: {kind: text, required: true, description: The device.}
  set_device:
    category: device
    description: Program a general-purpose device; its settings are given as their own keys (temp, time, speed...).
    parameters:
      device: {kind: text, required: true, description: The device.}
    extra_parameters:
      allowed: true
      description: Device-specific settings named directly as keys; never a literal `params` key.
      forbidden: [params]
      known_kinds: {temp: temperature, time: duration, speed: speed, force: force, CO2: percentage, wavelength: wavelength}
  put_into_device:
    category: device
    description: Put an object into a general-purpose device.
    parameters:
      device: {kind: text, required: true, description: The device.}
      object: {kind: text, required: true, description: What goes in.}
  take_out_device:
    category: device
    description: Take an object out of a general-purpose device and set it down on the bench.
    parameters:
      device: {kind: text, required: true, description: The device.}
      object: {kind: text, required: true, description: What comes out.}
  # --- coarse-grained biological operations ---
  resuspension:
    category: biological
    description: Pipette up and down below the surface a few times to bring cells back into suspension.
    parameters:
      object: {kind: text, required: true, description: The container holding the cells.}
      volume: {kind: volume, required: false, description: The volume the cells are resuspended in, when the text states it and no addition carries it.}
  microscopic_observe:
    category: biological
    description: Look at cells or tissue in a vessel under the microscope.
    parameters:
      object: {kind: text, required: true, description: The vessel observed.}
  cell_dilution:
    category: biological
    description: Add diluent to a cell suspension until it reaches a target density.
    parameters:
      target: {kind: text, required: true, description: The container holding the suspension.}
      diluent: {kind: text, required: true, description: What it is diluted with.}
      density: {kind: density, required: true, description: The target density.}
  cell_storage:
    category: biological
    description: Split a cell suspension into storage vials.
    parameters:
      source: {kind: text, required: true, description: The container holding the suspension.}
      container: {kind: text, required: true, description: The storage vials.}
      volume: {kind: volume, required: true, description: Volume per vial.}
      temp: {kind: temperature, required: false, description: The storage temperature, when the text states it (-80℃, 4℃).}
  cell_seed:
    category: biological
    description: Seed a cell suspension into a culture vessel or plate.
    parameters:
      source: {kind: text, required: true, description: The container holding the suspension.}
      plate: {kind: text, required: true, description: The culture vessel or plate.}
      volume: {kind: volume, required: true, description: Volume per vessel, or per well on a multiwell plate.}
  gradient_dilution:
    category: biological
    description: Make a concentration series of a test substance by serial dilution.
    parameters:
      solute: {kind: text, required: false, default: test substance, description: The substance diluted.}
      diluent: {kind: text, required: true, description: The diluting solution.}
  add_reagent_to_plate:
    category: biological
    description: Pipette a reagent into every well of a multiwell plate.
    parameters:
      reagent: {kind: text, required: true, description: The reagent.}
      plate: {kind: text, required: true, description: The plate.}
      volume: {kind: volume, required: true, description: Volume per well.}
  measure_cell_viability:
    category: biological
    description: Read absorbance on a plate reader and compute viability.
    parameters:
      object: {kind: text, required: true, description: The plate or sample read.}
      wavelength: {kind: wavelength, required: true, description: The reading wavelength.}
  count_cells_trypan_blue:
    category: biological
    description: Count live and dead cells by trypan-blue exclusion.
    parameters:
      source: {kind: text, required: true, description: The container holding the suspension counted.}
  filter_cell_suspension:
    category: biological
    description: Pass a cell suspension through a mesh or strainer and collect the filtrate.
    parameters:
      source: {kind: text, required: true, description: The container holding the suspension.}
      filter_tool: {kind: text, required: true, description: The mesh or strainer.}
      target: {kind: text, required: true, description: The container that collects the filtrate.}
      volume: {kind: volume, required: false, description: How much is passed through, when the text states it.}
  cut_in_piece:
    category: biological
    description: Mince tissue into small fragments.
    parameters:
      target: {kind: text, required: true, description: The tissue.}
      volume: {kind: size, required: true, description: The size of each fragment.}
