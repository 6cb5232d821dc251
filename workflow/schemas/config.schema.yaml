$schema: "https://json-schema.org/draft/2020-12/schema"
description: paperfold experiment configuration
type: object
properties:
  papers:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      properties:
        length: {type: number, exclusiveMinimum: 0, description: "length along the fold direction [m]"}
        width: {type: number, exclusiveMinimum: 0, description: "width [m]"}
        lgb: {type: number, exclusiveMinimum: 0, description: "gravito-bending length [m]"}
        penalty_ls_bar: {type: number, exclusiveMinimum: 0, default: 0.958}
      required: [length, width, lgb]
      additionalProperties: false
  rod:
    type: object
    properties:
      n_edges: {type: integer, minimum: 10}
    required: [n_edges]
  calibration:
    type: object
    properties:
      n_edges: {type: integer, minimum: 50}
      lbar_min: {type: number, exclusiveMinimum: 0}
      lbar_max: {type: number, exclusiveMinimum: 0, maximum: 12}
      n_points: {type: integer, minimum: 2}
    required: [n_edges, lbar_min, lbar_max, n_points]
    additionalProperties: false
required: [papers, rod, calibration]
