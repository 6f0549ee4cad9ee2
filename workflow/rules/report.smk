def all_targets():
    return data_targets() + figure_targets() + table_targets()
