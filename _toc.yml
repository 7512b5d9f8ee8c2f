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
