"""The pieces of validation/report.py: one module per part of VALIDATION.md.

Each part's module reads its folders under validation/ and offers

    BLOCKS    {block name: function returning the block's markdown}
    claims()  its rows of the claims table that opens VALIDATION.md

`document` collects them; `folders` reads a folder, `stats` holds the
arithmetic every verdict shares, `curve` a `J_a/J_o` curve against height.
To add a part: write its module with those two names and list it in
`document.PARTS`.
"""
