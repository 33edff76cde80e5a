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
    # beyond the table, only what neat-python 2.0 needs to read the file: it loads, and the
    # keys it adds change no value of the table
    config = load_neat_config(PAPER_CONFIG)
    assert config.pop_size == int(PAPER_TABLE["pop_size"])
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
    rates = [k for k in changed if k.endswith(("_mutate_power", "_mutate_rate", "_replace_rate", "_prob"))]
    assert changed and set(rates) == changed  # only how much a child changes, not the genome's shape
    for k in rates:  # and every one of them gentler
        assert float(tune["DefaultGenome"][k]) < float(paper["DefaultGenome"][k]), k


def _nav_config(name):
    from snakeneat.train.neat_setup import CONFIGS_DIR
    return CONFIGS_DIR / name


def test_relu_config_is_nav_with_relu_hidden_nodes():
    nav, relu = configparser.ConfigParser(), configparser.ConfigParser()
    nav.read(_nav_config("nav.ini"))
    relu.read(_nav_config("nav-relu.ini"))
    changed = {k for s in nav.sections() for k in nav[s] if nav[s][k] != relu[s][k]}
    assert "relu" in relu["DefaultGenome"]["activation_options"].split()
    assert relu["DefaultGenome"]["activation_default"] == nav["DefaultGenome"]["activation_default"] == "identity"
    assert not changed & {"num_inputs", "num_outputs", "num_hidden", "initial_connection", "feed_forward"}
    assert load_neat_config(_nav_config("nav.ini"), num_inputs=27).genome_config.hidden_activation is None
    assert load_neat_config(_nav_config("nav-relu.ini"), num_inputs=27).genome_config.hidden_activation == "relu"


@pytest.mark.parametrize("section,message", [
    ("[SnakeNEAT]\nhidden_activation = tanh\n", "hidden_activation = tanh is not one of activation_options"),
    ("[SnakeNEAT]\nhidden_activaton = relu\n", "unknown key 'hidden_activaton' in [SnakeNEAT]"),
])
def test_bad_hidden_activation_one_line(tmp_path, section, message):
    f = tmp_path / "variant.ini"
    f.write_text(_nav_config("nav-relu.ini").read_text().replace("[SnakeNEAT]\nhidden_activation = relu\n", section))
    with pytest.raises(NeatConfigError) as e:
        load_neat_config(f, num_inputs=27)
    assert message in str(e.value) and "\n" not in str(e.value)


def _bred(hidden: bool, generations=6):
    """Genomes of a few generations of breeding on made-up fitness, with or without the rule."""
    import neat

    from snakeneat.train.neat_setup import fast_crossover, hidden_activation
    config = load_neat_config(_nav_config("nav-relu.ini"), num_inputs=27)
    if not hidden:
        config.genome_config.hidden_activation = None
    pop = neat.Population(config, seed=7)

    def fitness(genomes, _config):
        for gid, g in genomes:
            g.fitness = float(len(g.nodes) + gid % 5)  # deterministic; favours grown genomes

    with fast_crossover(config), hidden_activation(config):
        pop.run(fitness, generations)
    return pop.population


def test_added_nodes_are_relu_and_outputs_stay_linear():
    pop = _bred(hidden=True)
    hidden = [n for g in pop.values() for k, n in g.nodes.items() if k not in (0, 1)]
    assert len(hidden) >= 10  # the rule was exercised
    assert {n.activation for n in hidden} == {"relu"}
    assert {g.nodes[k].activation for g in pop.values() for k in (0, 1)} == {"identity"}


def test_hidden_rule_changes_nothing_but_activations():
    with_rule, without = _bred(hidden=True), _bred(hidden=False)
    assert sorted(with_rule) == sorted(without)
    for gid, g in with_rule.items():
        h = without[gid]
        assert {k: (c.weight, c.enabled) for k, c in g.connections.items()} == \
               {k: (c.weight, c.enabled) for k, c in h.connections.items()}
        assert {k: n.bias for k, n in g.nodes.items()} == {k: n.bias for k, n in h.nodes.items()}
        assert {n.activation for n in h.nodes.values()} == {"identity"}
