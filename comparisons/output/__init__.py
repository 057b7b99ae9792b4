"""How results reach a person: numbers, Markdown tables and CSV files (:mod:`.tables`),
figure file formats and saving (:mod:`.figures`), and a stdout that holds exactly one JSON
object under ``--json`` (:mod:`.console`)."""
