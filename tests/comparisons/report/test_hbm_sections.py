"""The harmonic-balance section of the report: its text helpers."""



def test_two_folds_closer_than_the_shown_digits_are_told_apart():
    """The series reading's 6 N swing branch has two folds 0.0002 Hz apart; at 0.1 Hz they
    read "179.0, 179.0", a bistability that is not there to see; the text shows the digits
    that separate them and how narrow the bistable interval is."""
    from comparisons.report.hbm_sections import folds_text

    assert folds_text([750.62, 716.12]) == "750.6, 716.1"
    close = folds_text([179.03121, 179.03143])
    assert close.startswith("179.0312, 179.0314") and "0.00022 Hz" in close
    assert folds_text([]) == "none"
