# Table of contents of the book (Jupyter Book 1.x). Every page under book/ is listed here.
format: jb-book
root: book/intro
parts:
  - caption: Getting started
    chapters:
      - file: book/tools/index
        sections:
          - file: book/tools/pymunk
          - file: book/tools/dart
          - file: book/tools/meshcat
          - file: book/tools/control
          - file: book/tools/opencv
          - file: book/tools/exercises
  - caption: Papers
    chapters:
      - file: book/impedance/index
        sections:
          - file: book/impedance/model
          - file: book/impedance/identification
          - file: book/impedance/computed_torque
          - file: book/impedance/observer
          - file: book/impedance/impedance
          - file: book/impedance/results
          - file: book/impedance/exercises
      - file: book/localization/index
        sections:
          - file: book/localization/robot
          - file: book/localization/prediction
          - file: book/localization/weights
          - file: book/localization/resampling
          - file: book/localization/filter
          - file: book/localization/results
          - file: book/localization/exercises
      - file: book/fuzzy/index
        sections:
          - file: book/fuzzy/robot
          - file: book/fuzzy/controller
          - file: book/fuzzy/pid
          - file: book/fuzzy/anticollision
          - file: book/fuzzy/experiments
          - file: book/fuzzy/results
          - file: book/fuzzy/exercises
      - file: book/vision/index
        sections:
          - file: book/vision/orb
          - file: book/vision/matching
          - file: book/vision/marks
          - file: book/vision/camera
          - file: book/vision/sweep
          - file: book/vision/robot
          - file: book/vision/pickup
          - file: book/vision/results
          - file: book/vision/exercises
      - file: book/shaping/index
        sections:
          - file: book/shaping/model
          - file: book/shaping/modal
          - file: book/shaping/shapers
          - file: book/shaping/ace
          - file: book/shaping/simulations
          - file: book/shaping/results
          - file: book/shaping/exercises
      - file: book/restaurant/index
        sections:
          - file: book/restaurant/amcl
          - file: book/restaurant/navigation
          - file: book/restaurant/allocation
          - file: book/restaurant/service
          - file: book/restaurant/iot
          - file: book/restaurant/results
          - file: book/restaurant/exercises
  - caption: About this book
    chapters:
      - file: book/status
