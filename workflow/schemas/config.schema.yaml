$schema: "https://json-schema.org/draft/2020-12/schema"
description: configuration of the srbp workflow
type: object
properties:
  name:
    type: [string, "null"]
    pattern: "^[A-Za-z0-9_+-][A-Za-z0-9_.+-]*$"
    default: null
    description: >-
      the study's name, its results folder results/<name> when results is null; null = the
      stems of the --configfile files after config/config.yaml joined by +, else default
  results:
    type: [string, "null"]
    minLength: 1
    default: null
    description: >-
      output folder (any path); null = results/<name>, one folder per study
  profile:
    type: string
    enum: [full, main]
    default: full
    description: >-
      full = every configured representation, combination, sweep and person-order protocol;
      main = the main and pre-registered rows only, one person-order protocol per dataset, no
      sweeps (what to run first on a large dataset; srbp.study.profile)
  threads:
    type: integer
    minimum: 1
    default: 1
    description: threads of each heavy job (features, DTW)
  dask_scheduler:
    type: [string, "null"]
    default: null
    description: >-
      address of a distributed scheduler, [tcp://]host[:port] (the pattern is
      srbp.parallel.ADDRESS_PATTERN); null = local scheduler per job
    pattern: '^(?:(?:(?:tcp|tls|ucx|ws|wss)://)?(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\])(?::(?:[1-9][0-9]{0,3}|[1-5][0-9]{4}|6[0-4][0-9]{3}|65[0-4][0-9]{2}|655[0-2][0-9]|6553[0-5]))?|inproc://[0-9A-Za-z.:]+/[0-9]+/[0-9]+)$'
  datasets:
    type: object
    description: >-
      dataset name -> settings; the settings of each kind (sbu, synthetic, ...) are declared
      by the kind itself (srbp.datasets.registry) and checked when the study plan is built
    minProperties: 1
    propertyNames:
      pattern: "^[A-Za-z0-9_]+$"
    additionalProperties:
      type: [object, "null"]
  features:
    type: object
    description: feature-set name -> definition
    minProperties: 1
    propertyNames:
      pattern: "^[A-Za-z0-9_]+$"
    additionalProperties:
      type: object
      required: [kind]
      properties:
        kind:
          type: string
          enum: [rp, jd, srbp]
        level:
          type: string
          enum: [limb, body]
        pairs:
          type: string
          enum: [inter, intra, all]
        step:
          type: number
          exclusiveMinimum: 0
          description: feature-point spacing along bones, metres
        velocity:
          type: boolean
          default: false
          description: the per-frame rate of change of the values (central differences)
      additionalProperties: false
  representations:
    type: object
    description: representation name -> feature sets joined frame by frame before DTW
    minProperties: 1
    propertyNames:
      pattern: "^[A-Za-z0-9_]+$"
    additionalProperties:
      type: object
      required: [features]
      properties:
        features:
          type: array
          minItems: 1
          items:
            type: string
        scales:
          type: array
          items:
            type: number
            exclusiveMinimum: 0
        transforms:
          type: array
          description: >-
            one value transform per feature set, applied to its per-frame values before the
            scales / weights and the join (none = as extracted; log1p = log(1 + v)); default
            all none
          items:
            type: string
            enum: [none, log1p]
        weights:
          type: string
          enum: [fixed, train]
          default: fixed
          description: >-
            fixed = blocks joined with `scales`; train = per outer fold, each block weighted
            to equal variance on the training folds only (one DTW matrix per fold)
      additionalProperties: false
  dtw:
    type: object
    default: {}
    properties:
      window:
        type: [integer, "null"]
        minimum: 1
        default: null
      tile_size:
        description: >-
          sequences per tile side (one Dask task per tile), or auto: from the number of
          sequences and of worker threads (srbp.dtw.tiles.auto_tile_size)
        oneOf:
          - type: integer
            minimum: 1
          - type: string
            enum: [auto]
        default: auto
    additionalProperties: false
  evaluation:
    type: object
    properties:
      classifiers:
        type: array
        minItems: 1
        items:
          type: string
          enum: [svm_linear, nn1, svm_rbf_dtw]
      C_grid:
        type: array
        minItems: 1
        items:
          type: number
          exclusiveMinimum: 0
      sigma_grid:
        type: array
        minItems: 1
        default: [1]
        description: >-
          multipliers s of the svm_rbf_dtw kernel width (sigma_m = s x the median training
          distance of matrix m), chosen with C by the same inner CV; [1] = the median itself
        items:
          type: number
          exclusiveMinimum: 0
      combinations:
        type: object
        default: {}
        propertyNames:
          pattern: "^[A-Za-z0-9_+]+$"
        additionalProperties:
          type: array
          minItems: 2
          items:
            type: string
      main:
        type: array
        minItems: 1
        items:
          type: string
      preregistered:
        type: object
        description: >-
          the honest best figure: nested selection over exactly these evaluations x
          classifiers under one people protocol (fixed before its first run)
        properties:
          people:
            type: string
            enum: [ordered, unordered]
            default: unordered
          evaluations:
            type: array
            minItems: 1
            items:
              type: string
          classifiers:
            type: array
            minItems: 1
            items:
              type: string
              enum: [svm_linear, nn1, svm_rbf_dtw]
        required: [evaluations, classifiers]
        additionalProperties: false
    required: [classifiers, C_grid, main]
    additionalProperties: false
  sweeps:
    type: object
    default: {}
    properties:
      step:
        type: array
        items:
          type: number
          exclusiveMinimum: 0
        default: []
      C:
        type: array
        items:
          type: number
          exclusiveMinimum: 0
        default: []
      window:
        type: array
        items:
          type: integer
          minimum: 1
        default: []
      step_representation:
        type: string
        description: >-
          the representation evaluated at each step (Figure 2's series); default in
          srbp.study.DEFAULTS
      step_feature_set:
        type: string
        description: >-
          the feature set of step_representation whose step varies (kind srbp); default in
          srbp.study.DEFAULTS
    additionalProperties: false
  report:
    type: object
    default: {}
    properties:
      figure3_dataset:
        type: [string, "null"]
        default: null
        description: dataset whose sequences Figure 3 shows; null = the first real one
      figure3_representations:
        type: [array, "null"]
        default: null
        description: >-
          representations drawn in Figure 3; null = the configured ones of the defaults in
          srbp.study.DEFAULTS
        items:
          type: string
    additionalProperties: false
  inbox:
    type: object
    default: {}
    description: >-
      answers for the unlabelled datasets (labelled false, the inbox of new captures) against
      the labelled datasets' models: results/queries/<inbox>/<library>.parquet
    properties:
      k:
        type: integer
        minimum: 1
        default: 10
        description: neighbours listed per new capture
      model:
        type: [string, "null"]
        default: null
        description: >-
          the library model that classifies (a main evaluation, or selected); null = selected
          when the library has it, else its first main evaluation
      libraries:
        type: [array, "null"]
        default: null
        description: labelled datasets to answer against; null = every one with models
        items:
          type: string
    additionalProperties: false
additionalProperties: false
required: [datasets, features, representations, evaluation]
