format: [unclosed
