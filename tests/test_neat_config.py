"""The paper's NEAT config as shipped, and the validation in front of it."""

import configparser

import pytest

from snakeneat.neat_config import NeatConfigError, load_neat_config
from snakeneat.train.neat_setup import PAPER_CONFIG

# Table tab:neat_config of the paper, key for key
PAPER_TABLE = {
    "fitness_criterion": "max", "fitness_threshold": "1000", "pop_size": "100", "reset_on_extinction": "True",
    "activation_default": "identity", "activation_mutate_rate": "0.01", "activation_options": "identity",
    "aggregation_default": "sum", "aggregation_mutate_rate": "0.01", "aggregation_options": "sum",
    "bias_init_mean": "0.0", "bias_init_stdev": "2.0", "bias_max_value": "30.0", "bias_min_value": "-30.0",
    "bias_mutate_power": "1.5", "bias_mutate_rate": "0.7", "bias_replace_rate": "0.1",
    "compatibility_disjoint_coefficient": "1.0", "compatibility_weight_coefficient": "0.5",
    "conn_add_prob": "0.6", "conn_delete_prob": "0.3", "enabled_default": "True", "enabled_mutate_rate": "0.01",
    "feed_forward": "True", "initial_connection": "full_direct", "node_add_prob": "0.5", "node_delete_prob": "0.2",
    "num_hidden": "40", "num_inputs": "120", "num_outputs": "2", "response_init_mean": "0.0",
    "response_init_stdev": "2.0", "response_max_value": "30.0", "response_min_value": "-30.0",
    "response_mutate_power": "0.0", "response_mutate_rate": "0.0", "response_replace_rate": "0.0",
    "weight_init_mean": "0.0", "weight_init_stdev": "2.0", "weight_max_value": "30", "weight_min_value": "-30",
    "weight_mutate_power": "3.0", "weight_mutate_rate": "0.8", "weight_replace_rate": "0.3",
    "compatibility_threshold": "4.0", "species_fitness_func": "max", "max_stagnation": "20",
    "species_elitism": "2", "elitism": "2", "survival_threshold": "0.3",
}


def test_shipped_config_is_the_paper_table():
    parser = configparser.ConfigParser()
    parser.read(PAPER_CONFIG)
    values = {k: v for section in parser.sections() for k, v in parser[section].items()}
    assert {k: values[k] for k in PAPER_TABLE} == PAPER_TABLE
    assert set(values) - set(PAPER_TABLE) == {"no_fitness_termination"}  # what neat-python 2.0 requires
    load_neat_config(PAPER_CONFIG)


def _variant(tmp_path, old, new):
    text = PAPER_CONFIG.read_text().replace(old, new)
    f = tmp_path / "variant.ini"
    f.write_text(text)
    return f


@pytest.mark.parametrize("old,new,message", [
    ("conn_add_prob ", "conn_add_prb ", "unknown key 'conn_add_prb' in [DefaultGenome]"),
    ("num_inputs              = 120", "num_inputs              = 119", "num_inputs = 119"),
    ("num_outputs             = 2", "num_outputs             = 3", "num_outputs = 3"),
    ("feed_forward            = True", "feed_forward            = False", "feed_forward must be True"),
    ("pop_size              = 100", "pop_sise              = 100", "variant.ini"),
])
def test_bad_configs_one_line(tmp_path, old, new, message):
    with pytest.raises(NeatConfigError) as e:
        load_neat_config(_variant(tmp_path, old, new))
    assert message in str(e.value) and "\n" not in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(NeatConfigError, match="no such NEAT config"):
        load_neat_config(tmp_path / "none.ini")


def test_finetune_config_is_the_paper_one_with_gentle_mutation():
    import configparser

    from snakeneat.train.neat_setup import CONFIGS_DIR
    paper, tune = configparser.ConfigParser(), configparser.ConfigParser()
    paper.read(PAPER_CONFIG)
    tune.read(CONFIGS_DIR / "finetune.ini")
    load_neat_config(CONFIGS_DIR / "finetune.ini")
    changed = {k for s in paper.sections() for k in paper[s] if paper[s][k] != tune[s][k]}
    assert changed == {"bias_mutate_power", "bias_mutate_rate", "bias_replace_rate", "weight_mutate_power",
                       "weight_mutate_rate", "weight_replace_rate", "conn_add_prob", "conn_delete_prob",
                       "node_add_prob", "node_delete_prob"}
    assert float(tune["DefaultGenome"]["weight_mutate_power"]) < float(paper["DefaultGenome"]["weight_mutate_power"])
